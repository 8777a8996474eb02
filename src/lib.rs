//! edgeflux: analytic fillet highlights for sharp-edged CAD meshes.
//!
//! The pipeline, one module per stage:
//! [`mod@load`] → [`mod@weld`] → [`edges`] (detect) → [`fillet`] (fit radii) →
//! [`mod@annotate`] → [`mod@write`]; [`mod@stored`] reads an annotation back and
//! [`mod@inspect`] reports on a file; [`mod@compare`] measures a layer against a
//! Cycles reference. [`parts`] generates the CAD-like fixture
//! parts and benchmark meshes.
#![forbid(unsafe_code)]
// Colour channels are indexed 0..3 in parallel arrays; the index form reads best.
#![allow(clippy::needless_range_loop)]

pub mod annotate;
pub mod compare;
pub mod edge_pass;
pub mod edges;
pub mod error;
pub mod fillet;
pub mod inspect;
pub mod load;
pub mod parts;
pub mod render;
pub mod shade;
pub mod stored;
#[cfg(test)]
mod test_rng;
pub mod weld;
pub mod write;

pub use annotate::{annotate, AnnotateOptions, Annotation, RadiusSpec};
pub use error::{Error, Result};
pub use load::{load, ReadOptions};

use std::path::Path;

/// Summary of one `annotate_file` run.
#[derive(Clone, Debug)]
pub struct AnnotateSummary {
    pub annotation: Annotation,
    pub warnings: Vec<String>,
}

/// Load `input`, annotate it and write the result to `output`: the library
/// form of `edgeflux annotate`.
pub fn annotate_file(
    input: &Path,
    output: &Path,
    read: &ReadOptions,
    options: &AnnotateOptions,
    write_options: &write::WriteOptions,
) -> Result<AnnotateSummary> {
    options.validate()?;
    write::container_for(output)?;
    let loaded = load(input, read)?;
    let annotation = annotate(&loaded, options)?;
    let mut warnings = loaded.warnings.clone();
    warnings.extend(annotation.radius_warnings());
    warnings.extend(write::write(
        &loaded.document,
        &annotation,
        output,
        write_options,
    )?);
    Ok(AnnotateSummary {
        annotation,
        warnings,
    })
}
