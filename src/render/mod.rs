//! `edgeflux render`: the multi-pass CPU renderer.
//!
//! Stages: [`scene`] builds the world-space scene (camera, lights,
//! materials, annotated edges, and the closed [`solids`] whose back faces
//! no camera ray reaches first) → [`bvh`] for shadow rays → [`face`], the
//! rasterised, supersampled face pass (without those back faces), which
//! also tells the light of the face [`strips`] the fillets replace →
//! [`crate::edge_pass`], the fillets as a luminous wireframe → the
//! composite: the edge layer plus the faces less those strips, of pixel
//! area `cut` ([`faces_left`]: `face − cut × strip radiance`, or
//! `face × (1 − cut / face.A)` where no face sample fell in a strip),
//! plus the fillets' diffuse light, which the edge layer leaves out →
//! [`output`]: a multi-layer EXR and PNG previews.

pub mod bvh;
pub mod coverage;
pub mod face;
pub mod output;
pub mod scene;
pub mod solids;
pub mod strips;
pub mod texture;

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use crate::edge_pass::splat::{render_edges, EdgeBuffers};
use crate::error::{Error, Result};
use crate::load::{load, Loaded, ReadOptions};
use crate::shade::principled::Model;
pub use face::{FaceBuffers, Sampling};
pub use scene::{CameraChoice, Scene};

/// Largest accepted image side, in pixels.
pub const MAX_SIDE: usize = 16384;

/// Settings of one render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: usize,
    pub height: usize,
    pub camera: CameraChoice,
    /// Exposure of the PNG previews, in stops (the EXR stays linear).
    pub exposure: f64,
    pub model: Model,
    pub sampling: Sampling,
    /// Write float16 instead of float32.
    pub half: bool,
    /// Also write depth, normal, face-id and edge-id layers.
    pub extra_layers: bool,
    /// Directory for PNG previews, if any.
    pub png: Option<PathBuf>,
    pub quiet: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 960,
            height: 720,
            camera: CameraChoice::First,
            exposure: 0.0,
            model: Model::Principled,
            sampling: Sampling::default(),
            half: false,
            extra_layers: true,
            png: None,
            quiet: false,
        }
    }
}

impl RenderOptions {
    /// Refuse sizes and rates that cannot make a sensible image.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("--width", self.width), ("--height", self.height)] {
            if v == 0 || v > MAX_SIDE {
                return Err(Error::Options(format!(
                    "{name} {v}: must be between 1 and {MAX_SIDE} pixels"
                )));
            }
        }
        if self.width * self.height > 64 << 20 {
            return Err(Error::Options(format!(
                "{}×{}: more than 64 megapixels; render in pieces",
                self.width, self.height
            )));
        }
        let s = self.sampling;
        if s.base == 0 || s.base > 16 || s.refine > 64 {
            return Err(Error::Options(format!(
                "samples {}² (refined {}²): the base must be 1–16 per side, the refinement at most 64",
                s.base, s.refine
            )));
        }
        if let Model::Blinn { exponent } = self.model {
            if !(exponent.is_finite() && (0.0..=100_000.0).contains(&exponent)) {
                return Err(Error::Options(format!(
                    "--exponent {exponent}: must be between 0 and 100000"
                )));
            }
        }
        if !self.exposure.is_finite() || self.exposure.abs() > 64.0 {
            return Err(Error::Options(format!(
                "--exposure {}: must be within ±64 stops",
                self.exposure
            )));
        }
        Ok(())
    }
}

/// A finished render.
pub struct Frame {
    pub width: usize,
    pub height: usize,
    pub face: FaceBuffers,
    pub edge: EdgeBuffers,
    pub composite: Vec<[f32; 3]>,
    pub composite_alpha: Vec<f32>,
    pub summary: Summary,
}

/// What a render did, for the one-line report.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub seconds: f64,
    pub face_seconds: f64,
    pub edge_seconds: f64,
    pub triangles: usize,
    pub edges: usize,
    pub edges_drawn: usize,
    /// Corner patches drawn (some part in view).
    pub corners_drawn: usize,
    pub lights: usize,
    pub default_lights: bool,
    pub camera: String,
    /// The input was not annotated and was annotated in memory.
    pub annotated_in_memory: bool,
    pub warnings: Vec<String>,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "rendered in {} s (faces {} s, edges {} s): {} triangles, {} edges ({} in view), {} corner{}, {} light{}{}, camera {}",
            three_digits(self.seconds),
            three_digits(self.face_seconds),
            three_digits(self.edge_seconds),
            self.triangles,
            self.edges,
            self.edges_drawn,
            self.corners_drawn,
            if self.corners_drawn == 1 { "" } else { "s" },
            self.lights,
            if self.lights == 1 { "" } else { "s" },
            if self.default_lights { " (default rig)" } else { "" },
            self.camera
        )
    }
}

/// Seconds to three significant digits (at least one decimal): 12.3,
/// 1.23, 0.123, 0.0123. A small scene's passes take hundredths of a
/// second, and the benchmarks read their times from the summary.
fn three_digits(seconds: f64) -> String {
    let decimals = if seconds >= 10.0 {
        1
    } else if seconds > 0.0 {
        (2.0 - seconds.log10().floor()).clamp(2.0, 6.0) as usize
    } else {
        2
    };
    format!("{seconds:.decimals$}")
}

fn progress_bar(quiet: bool, label: &'static str) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>7} [{bar:32}] {pos}/{len} {elapsed}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label);
    bar
}

/// What the composite keeps of a pixel's faces: their light (`radiance`,
/// premultiplied by their `coverage` of the pixel) less the face strips
/// the fillets replace, of pixel area `cut` (which lies inside that
/// coverage), and the fraction of their coverage kept.
///
/// The strips' light is their area times their own radiance, which the
/// face samples that landed in them tell (`strip`): ∫_pixel L − cut · L̄_strips.
/// Where no sample landed in them, the strips are taken to be as bright
/// as the faces' mean over the pixel, and the fraction 1 − cut / coverage
/// of the light stays (where the faces cover the whole pixel this is the
/// issue's face × (1 − A); at a silhouette the strips are the whole of the
/// face's part of the pixel, and nothing of it must stay).
pub fn faces_left(
    radiance: [f32; 3],
    coverage: f32,
    cut: f32,
    strip: Option<[f32; 3]>,
) -> ([f32; 3], f32) {
    let kept = if coverage > 0.0 {
        (1.0 - cut / coverage).max(0.0)
    } else {
        1.0
    };
    let left = match strip {
        Some(strip) if cut > 0.0 && kept > 0.0 => {
            std::array::from_fn(|c| (radiance[c] - cut * strip[c]).max(0.0))
        }
        _ => radiance.map(|v| v * kept),
    };
    (left, kept)
}

/// Render a loaded document. An unannotated input is annotated in memory
/// with the default settings (reported in the summary).
pub fn render(loaded: &Loaded, options: &RenderOptions) -> Result<Frame> {
    options.validate()?;
    let start = Instant::now();
    let mut warnings = loaded.warnings.clone();
    let stored = crate::stored::read_stored(&loaded.document)?;
    let annotated_in_memory = stored.is_none();
    let stored = match stored {
        Some(s) => s,
        None => {
            let annotation = crate::annotate(loaded, &crate::AnnotateOptions::default())?;
            warnings.extend(annotation.radius_warnings());
            annotation_to_stored(&annotation)
        }
    };
    let scene = scene::build(
        loaded,
        Some(&stored),
        &options.camera,
        options.width,
        options.height,
    )?;
    warnings.extend(scene.warnings.iter().cloned());
    // The materials' tables (computed on first use) while the BVH builds.
    let (bvh, prepared) = rayon::join(
        || bvh::Bvh::build(&scene.positions, &scene.triangles),
        || -> Vec<_> {
            // In parallel: a textured scene has a material per distinct
            // fillet material (`Scene::give_edges_their_textures`).
            scene
                .materials
                .par_iter()
                .enumerate()
                .map(|(i, m)| {
                    let prepared = m.prepare(options.model);
                    // A roughness texture: the material at the tables'
                    // roughness nodes, to prepare it at any roughness.
                    match scene.material_textures.get(i) {
                        Some(t) if t.metallic_roughness.is_some() => {
                            prepared.with_roughness_nodes(m)
                        }
                        _ => prepared,
                    }
                })
                .collect()
        },
    );
    let bar = progress_bar(options.quiet, "faces");
    let t_face = Instant::now();
    let face = face::render_faces(&scene, &bvh, &prepared, options.sampling, &bar);
    bar.finish_and_clear();
    let face_seconds = t_face.elapsed().as_secs_f64();
    if face.coverage.iter().all(|&c| c == 0.0) {
        warnings.push(format!(
            "no geometry is in view of camera '{}'; the image is empty",
            scene.camera.name
        ));
    }
    let bar = progress_bar(options.quiet, "edges");
    let t_edge = Instant::now();
    let edge = render_edges(&scene, &bvh, &face, &prepared, &bar);
    bar.finish_and_clear();
    let edge_seconds = t_edge.elapsed().as_secs_f64();
    let n = options.width * options.height;
    let mut composite = vec![[0.0f32; 3]; n];
    let mut composite_alpha = vec![0.0f32; n];
    for i in 0..n {
        let coverage = face.coverage[i];
        let (faces_left, kept) = faces_left(
            face.radiance[i],
            coverage,
            edge.cut[i],
            face.strip_radiance[i],
        );
        for c in 0..3 {
            composite[i][c] = edge.radiance[i][c] + edge.diffuse[i][c] + faces_left[c];
        }
        composite_alpha[i] = (coverage * kept + edge.coverage[i]).min(1.0);
    }
    let summary = Summary {
        seconds: start.elapsed().as_secs_f64(),
        face_seconds,
        edge_seconds,
        triangles: scene.triangles.len(),
        edges: scene.edges.len(),
        edges_drawn: edge.drawn,
        corners_drawn: edge.corners,
        lights: scene.lights.len(),
        default_lights: scene.default_lights,
        camera: scene.camera.name.clone(),
        annotated_in_memory,
        warnings,
    };
    Ok(Frame {
        width: options.width,
        height: options.height,
        face,
        edge,
        composite,
        composite_alpha,
        summary,
    })
}

/// The in-memory form of a fresh annotation, as [`crate::stored`] reads it.
pub(crate) fn annotation_to_stored(
    annotation: &crate::Annotation,
) -> Vec<crate::stored::StoredMesh> {
    annotation
        .meshes
        .iter()
        .map(|m| crate::stored::StoredMesh {
            mesh: m.mesh,
            record: serde_json::Value::Null,
            edges: m.edges.clone(),
        })
        .collect()
}

fn split(rgb: &[[f32; 3]], c: usize) -> Vec<f32> {
    rgb.iter().map(|p| p[c]).collect()
}

/// Write `frame` to `out` (EXR) and, if asked, PNG previews.
pub fn write_frame(frame: &Frame, out: &Path, options: &RenderOptions) -> Result<Vec<PathBuf>> {
    use output::{Plane, PlaneData};
    let mut planes = Vec::new();
    for (layer, rgb, alpha) in [
        ("face", &frame.face.radiance, None),
        ("edge", &frame.edge.radiance, Some(&frame.edge.coverage)),
        ("composite", &frame.composite, Some(&frame.composite_alpha)),
    ] {
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            planes.push(Plane {
                name: format!("{layer}.{name}"),
                data: PlaneData::Float(split(rgb, c)),
            });
        }
        if let Some(a) = alpha {
            planes.push(Plane {
                name: format!("{layer}.A"),
                data: PlaneData::Float(a.clone()),
            });
        }
    }
    if options.extra_layers {
        planes.push(Plane {
            name: "depth.Z".into(),
            data: PlaneData::Float(frame.face.depth.clone()),
        });
        for (c, name) in ["X", "Y", "Z"].iter().enumerate() {
            planes.push(Plane {
                name: format!("normal.{name}"),
                data: PlaneData::Float(split(&frame.face.normal, c)),
            });
        }
        planes.push(Plane {
            name: "faceid".into(),
            data: PlaneData::Id(&frame.face.face_id),
        });
        planes.push(Plane {
            name: "edgeid".into(),
            data: PlaneData::Id(&frame.edge.edge_id),
        });
    }
    output::write_exr(out, frame.width, frame.height, planes, options.half)?;
    let mut written = vec![out.to_path_buf()];
    if let Some(dir) = &options.png {
        std::fs::create_dir_all(dir).map_err(|source| Error::Write {
            file: dir.clone(),
            source,
        })?;
        let e = options.exposure;
        let face = output::preview(frame.width, frame.height, &frame.face.radiance, e);
        let edge = output::preview(frame.width, frame.height, &frame.edge.radiance, e);
        let comp = output::preview(frame.width, frame.height, &frame.composite, e);
        for (name, img) in [
            ("face.png", &face),
            ("edge.png", &edge),
            ("composite.png", &comp),
        ] {
            let p = dir.join(name);
            output::save_png(&p, img)?;
            written.push(p);
        }
        let sheet = output::contact_sheet(&[&face, &edge, &comp]);
        let p = dir.join("contact.png");
        output::save_png(&p, &sheet)?;
        written.push(p);
    }
    Ok(written)
}

/// Load, render and write: the library form of `edgeflux render`.
pub fn render_file(
    input: &Path,
    out: &Path,
    read: &ReadOptions,
    options: &RenderOptions,
) -> Result<(Summary, Vec<PathBuf>)> {
    options.validate()?;
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !parent.is_dir() {
            return Err(Error::Write {
                file: out.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("directory {} does not exist", parent.display()),
                ),
            });
        }
    }
    let loaded = load(input, read)?;
    let frame = render(&loaded, options)?;
    let written = write_frame(&frame, out, options)?;
    Ok((frame.summary, written))
}

#[cfg(test)]
mod tests {
    use super::{faces_left, three_digits};

    /// The summary's times keep three significant digits.
    #[test]
    fn times_print_to_three_digits() {
        let printed = [12.345, 1.2345, 0.12345, 0.012345, 0.0, 9.999].map(three_digits);
        assert_eq!(
            printed,
            ["12.3", "1.23", "0.123", "0.0123", "0.00", "10.00"]
        );
    }

    /// The faces keep their light less the strips' area times the strips'
    /// own radiance when samples told it; else the pixel's mean stands for
    /// the strips; never below zero.
    #[test]
    fn the_composite_takes_away_the_strips_at_their_own_radiance() {
        // Whole pixel covered at radiance 2 on average, a strip of 0.25 of
        // it at 6 (a glint along the edge): 2 − 0.25 × 6 = 0.5 stays,
        // where the mean would keep 2 × 0.75 = 1.5.
        let (left, kept) = faces_left([2.0; 3], 1.0, 0.25, Some([6.0, 0.0, 2.0]));
        assert_eq!(left, [0.5, 2.0, 1.5]);
        assert_eq!(kept, 0.75);
        assert_eq!(faces_left([2.0; 3], 1.0, 0.25, None).0, [1.5; 3]);
        // A silhouette: the faces cover half the pixel (radiance 1 there,
        // 0.5 premultiplied), all of it strips: nothing stays either way.
        assert_eq!(faces_left([0.5; 3], 0.5, 0.5, Some([1.0; 3])).0, [0.0; 3]);
        assert_eq!(faces_left([0.5; 3], 0.5, 0.5, None).0, [0.0; 3]);
        // No strip in the pixel: the faces whole, even if a sample (of a
        // strip the edge pass found hidden) landed in one.
        assert_eq!(faces_left([0.5; 3], 1.0, 0.0, Some([9.0; 3])).0, [0.5; 3]);
        // Strips brighter than the samples made the rest: clamped at zero.
        assert_eq!(faces_left([1.0; 3], 1.0, 0.5, Some([4.0; 3])).0, [0.0; 3]);
    }
}
