//! `compare`: measure one of our layers against a Cycles reference.
//!
//! Inputs are checked first, as pbrt's `imgtool diff` does: both files must
//! have the same resolution and the channels asked for. Then the metrics of
//! [`metrics`] are taken over the covered pixels, minus the pixels that
//! strict checks leave out (around projected corners and approximate
//! edges, from the reference's masks), and held against tolerances.

pub mod exrio;
pub mod metrics;
pub mod report;

use std::path::{Path, PathBuf};

use serde::Serialize;

pub use exrio::{read_channels, write_layers, Rgb};
pub use metrics::{band_flux, compare as compare_images, EdgeFlux, Metrics};
pub use report::write_report;

use crate::error::{Error, Result};

/// Which of our layers to compare, and the reference file it matches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Layer {
    Face,
    Edge,
    Composite,
}

impl Layer {
    pub const ALL: [Layer; 3] = [Layer::Face, Layer::Edge, Layer::Composite];

    /// The layer's name in our EXR.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Face => "face",
            Layer::Edge => "edge",
            Layer::Composite => "composite",
        }
    }

    /// The file of a reference directory (`plugins/blender/reference.py`)
    /// that holds this layer's truth.
    pub fn reference_file(self) -> &'static str {
        match self {
            Layer::Face => "face.exr",
            Layer::Edge => "edge.exr",
            Layer::Composite => "full.exr",
        }
    }

    /// Pixels count as covered above this fraction of the reference's peak.
    fn coverage_fraction(self) -> f64 {
        match self {
            Layer::Edge => 1e-3,
            _ => 1e-6,
        }
    }
}

/// Tolerances; `None` leaves a check out.
#[derive(Clone, Debug, Serialize)]
pub struct Tolerances {
    /// |flux ratio − 1|.
    pub flux: Option<f64>,
    /// Relative RMSE over covered pixels (blurred 3×3 when `subpixel`).
    pub rel_rmse: Option<f64>,
    /// Relative mean absolute error.
    pub rel_mae: Option<f64>,
    /// |band flux ratio − 1| for each edge carrying at least
    /// `band_min_share` of the layer's flux.
    pub band: Option<f64>,
    pub band_min_share: f64,
    /// Use the 3×3-blurred RMSE (for sub-pixel fillets).
    pub subpixel: bool,
}

impl Tolerances {
    /// The acceptance tolerances of the face, edge and composite layers:
    /// face flux 1% and RMSE 3%; edge flux 3%, band flux 5% for edges with
    /// at least 1% of the flux, RMSE 10%; composite MAE 2% of its mean.
    pub fn for_layer(layer: Layer) -> Self {
        let none = Tolerances {
            flux: None,
            rel_rmse: None,
            rel_mae: None,
            band: None,
            band_min_share: 0.01,
            subpixel: false,
        };
        match layer {
            Layer::Face => Tolerances {
                flux: Some(0.01),
                rel_rmse: Some(0.03),
                ..none
            },
            Layer::Edge => Tolerances {
                flux: Some(0.03),
                rel_rmse: Some(0.10),
                band: Some(0.05),
                ..none
            },
            Layer::Composite => Tolerances {
                rel_mae: Some(0.02),
                ..none
            },
        }
    }
}

/// Options for [`compare`].
#[derive(Clone, Debug)]
pub struct CompareOptions {
    pub layer: Layer,
    pub tolerances: Tolerances,
    /// Extra masks (PNG, nonzero = leave the pixel out).
    pub masks: Vec<PathBuf>,
    /// Use the masks found in a reference directory (default true).
    pub reference_masks: bool,
}

impl CompareOptions {
    pub fn new(layer: Layer) -> Self {
        CompareOptions {
            layer,
            tolerances: Tolerances::for_layer(layer),
            masks: Vec::new(),
            reference_masks: true,
        }
    }
}

/// One tolerance check.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub name: String,
    pub value: f64,
    pub tolerance: f64,
    pub ok: bool,
}

/// The result of comparing one layer.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub layer: Layer,
    pub ours: String,
    pub reference: String,
    pub width: usize,
    pub height: usize,
    /// Metrics over the covered pixels outside the exclusion masks.
    pub metrics: Metrics,
    /// Total flux over every pixel outside the exclusion masks.
    pub flux_ratio_unmasked_pixels: f64,
    /// Pixels left out by the masks.
    pub excluded_pixels: usize,
    pub masks: Vec<String>,
    /// Per-edge band flux (edge layer), when edge ids are known.
    pub bands: Option<Vec<EdgeFlux>>,
    /// Where the edge ids came from.
    pub edge_ids_source: Option<String>,
    pub checks: Vec<Check>,
    pub ok: bool,
    #[serde(skip)]
    pub images: Option<(Rgb, Rgb, Vec<bool>)>,
}

impl Comparison {
    /// Why the comparison has no per-edge band flux (when `bands` is None).
    pub fn why_no_bands(&self) -> &'static str {
        if self.layer == Layer::Edge {
            "no edge ids: neither an edgeid channel in ours nor a reference edge_ids.exr"
        } else {
            "band flux is measured on the edge layer only"
        }
    }
}

/// Where a reference layer and its masks are. The masks (corners and
/// approximate fillets) concern the fillets, so the face layer, which has
/// none, is compared over all its pixels.
fn reference_source(reference: &Path, layer: Layer, use_masks: bool) -> (PathBuf, Vec<PathBuf>) {
    if reference.is_dir() {
        let masks = if use_masks && layer != Layer::Face {
            ["mask_corners.png", "mask_approximate.png"]
                .iter()
                .map(|m| reference.join(m))
                .filter(|p| p.exists())
                .collect()
        } else {
            Vec::new()
        };
        (reference.join(layer.reference_file()), masks)
    } else {
        (reference.to_path_buf(), Vec::new())
    }
}

fn read_mask(file: &Path, width: usize, height: usize) -> Result<Vec<bool>> {
    let img = image::open(file)
        .map_err(|e| Error::Invalid {
            file: file.to_path_buf(),
            path: "PNG".into(),
            message: e.to_string(),
        })?
        .to_luma8();
    if (img.width() as usize, img.height() as usize) != (width, height) {
        return Err(Error::Invalid {
            file: file.to_path_buf(),
            path: "mask".into(),
            message: format!(
                "is {}×{} but the images are {width}×{height}",
                img.width(),
                img.height()
            ),
        });
    }
    Ok(img.pixels().map(|p| p.0[0] > 127).collect())
}

/// The edge-id channel of our file, if it has one.
fn edge_ids(channels: &exrio::Channels) -> Option<&Vec<f32>> {
    ["edgeid", "edgeid.id", "edgeid.V", "edgeid.R"]
        .iter()
        .find_map(|n| channels.channel(n))
}

/// Compare layer `options.layer` of `ours` (our multi-layer EXR) with
/// `reference` (an EXR whose default layer is the truth, or a reference
/// directory written by `plugins/blender/reference.py`).
pub fn compare(ours: &Path, reference: &Path, options: &CompareOptions) -> Result<Comparison> {
    let layer = options.layer;
    let (reference_file, mut masks) = reference_source(reference, layer, options.reference_masks);
    masks.extend(options.masks.iter().cloned());
    let our_channels = read_channels(ours)?;
    let ref_channels = read_channels(&reference_file)?;
    if (our_channels.width, our_channels.height) != (ref_channels.width, ref_channels.height) {
        return Err(Error::Invalid {
            file: ours.to_path_buf(),
            path: "resolution".into(),
            message: format!(
                "is {}×{} but the reference {} is {}×{}",
                our_channels.width,
                our_channels.height,
                reference_file.display(),
                ref_channels.width,
                ref_channels.height
            ),
        });
    }
    // Ours is normally our multi-layer EXR; a plain EXR (a Cycles render of
    // our own, as the equal-error benchmark makes) is read by its default
    // layer.
    let ours_rgb = match our_channels.rgb(ours, layer.name()) {
        Err(_) if our_channels.rgb_layers().iter().any(|l| l.is_empty()) => {
            our_channels.rgb(ours, "")?
        }
        other => other?,
    };
    let ref_layer = if ref_channels.rgb_layers().iter().any(|l| l.is_empty()) {
        ""
    } else {
        layer.name()
    };
    let ref_rgb = ref_channels.rgb(&reference_file, ref_layer)?;
    let (w, h) = (ours_rgb.width, ours_rgb.height);
    let mut excluded = vec![false; w * h];
    for m in &masks {
        for (e, v) in excluded.iter_mut().zip(read_mask(m, w, h)?) {
            *e |= v;
        }
    }
    let fraction = layer.coverage_fraction();
    let (cov_ref, cov_ours) = (
        metrics::covered(&ref_rgb, fraction),
        metrics::covered(&ours_rgb, fraction),
    );
    let strict: Vec<bool> = (0..w * h)
        .map(|i| (cov_ref[i] || cov_ours[i]) && !excluded[i])
        .collect();
    let open: Vec<bool> = excluded.iter().map(|e| !e).collect();
    let m = metrics::compare(&ours_rgb, &ref_rgb, Some(&strict));
    let all = metrics::compare(&ours_rgb, &ref_rgb, Some(&open));
    // Edge ids: our edge-id AOV, else the reference directory's
    // edge_ids.exr (each visible fillet's pixels, from reference.py).
    let reference_ids = if reference.is_dir() && reference.join("edge_ids.exr").exists() {
        let ids = read_channels(&reference.join("edge_ids.exr"))?;
        if (ids.width, ids.height) != (w, h) {
            return Err(Error::Invalid {
                file: reference.join("edge_ids.exr"),
                path: "resolution".into(),
                message: format!("is {}×{} but the images are {w}×{h}", ids.width, ids.height),
            });
        }
        ids.channel("id")
            .cloned()
            .map(|v| (v, reference.join("edge_ids.exr").display().to_string()))
    } else {
        None
    };
    let (ids, edge_ids_source) = match edge_ids(&our_channels) {
        Some(ids) => (
            Some(ids.clone()),
            Some(format!("{} (edgeid)", ours.display())),
        ),
        None => match reference_ids {
            Some((v, source)) => (Some(v), Some(source)),
            None => (None, None),
        },
    };
    let bands = if layer == Layer::Edge {
        ids.as_ref()
            .map(|ids| band_flux(&ours_rgb, &ref_rgb, ids, Some(&open)))
    } else {
        None
    };

    let t = &options.tolerances;
    let mut checks = Vec::new();
    let mut check = |name: &str, value: f64, tolerance: Option<f64>| {
        if let Some(tol) = tolerance {
            checks.push(Check {
                name: name.to_string(),
                value,
                tolerance: tol,
                ok: value.is_finite() && value <= tol,
            });
        }
    };
    check(
        "total flux |ratio − 1|",
        (all.flux_ratio - 1.0).abs(),
        t.flux,
    );
    let (rmse_name, rmse) = if t.subpixel {
        ("relative RMSE, 3×3 blur", m.rel_rmse_blur3)
    } else {
        ("relative RMSE", m.rel_rmse)
    };
    check(rmse_name, rmse, t.rel_rmse);
    check("relative MAE", m.rel_mae, t.rel_mae);
    if let (Some(tol), Some(bands)) = (t.band, &bands) {
        let total: f64 = bands.iter().map(|b| b.reference).sum();
        for b in bands
            .iter()
            .filter(|b| total > 0.0 && b.reference >= t.band_min_share * total)
        {
            check(
                &format!("edge {} band flux |ratio − 1|", b.id),
                (b.ours / b.reference - 1.0).abs(),
                Some(tol),
            );
        }
    }
    let ok = checks.iter().all(|c| c.ok);
    Ok(Comparison {
        layer,
        ours: ours.display().to_string(),
        reference: reference_file.display().to_string(),
        width: w,
        height: h,
        metrics: m,
        flux_ratio_unmasked_pixels: all.flux_ratio,
        excluded_pixels: excluded.iter().filter(|e| **e).count(),
        masks: masks.iter().map(|p| p.display().to_string()).collect(),
        bands,
        edge_ids_source,
        checks,
        ok,
        images: Some((ours_rgb, ref_rgb, excluded)),
    })
}

/// The comparison as text for a terminal.
pub fn format_comparison(c: &Comparison) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let m = &c.metrics;
    let _ = writeln!(
        s,
        "{} layer: {} vs {} ({}×{})",
        c.layer.name(),
        c.ours,
        c.reference,
        c.width,
        c.height
    );
    let _ = writeln!(
        s,
        "  total flux ratio        {:.5}  (ours {:.6e}, reference {:.6e})",
        c.flux_ratio_unmasked_pixels, m.flux_ours, m.flux_reference
    );
    let _ = writeln!(
        s,
        "  relative RMSE           {:.5}  over {} covered pixels",
        m.rel_rmse, m.pixels
    );
    let _ = writeln!(s, "  relative RMSE, 3×3 blur {:.5}", m.rel_rmse_blur3);
    let _ = writeln!(s, "  relative MAE            {:.5}", m.rel_mae);
    if c.excluded_pixels > 0 {
        let _ = writeln!(
            s,
            "  {} pixels left out by masks (corners, approximate edges)",
            c.excluded_pixels
        );
    }
    match &c.bands {
        Some(b) => {
            let _ = writeln!(
                s,
                "  per-edge band flux: {} edges (ids from {})",
                b.len(),
                c.edge_ids_source.as_deref().unwrap_or("?")
            );
        }
        None => {
            let _ = writeln!(s, "  per-edge band flux: n/a ({})", c.why_no_bands());
        }
    }
    for k in &c.checks {
        let _ = writeln!(
            s,
            "  [{}] {} = {:.5} (tolerance {})",
            if k.ok { "pass" } else { "FAIL" },
            k.name,
            k.value,
            k.tolerance
        );
    }
    s
}
