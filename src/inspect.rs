//! `inspect`: what a file holds: meshes, triangles, edges by kind, radii.

use serde::Serialize;

use crate::annotate::{annotate, radius_stats, AnnotateOptions, RadiusStats};
use crate::error::Result;
use crate::load::Loaded;
use crate::stored::read_stored;

/// Edge totals by kind. Scripts rely on the first four names.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
pub struct EdgeTotals {
    pub convex: usize,
    pub concave: usize,
    pub boundary: usize,
    pub non_manifold: usize,
    /// Edges over the angle that the file's normals shade smooth: not
    /// features (0 in files annotated before it was counted).
    pub smooth_shaded: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct RadiusSummary {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub clamped: usize,
}

impl RadiusSummary {
    fn new(s: RadiusStats, clamped: usize) -> Self {
        RadiusSummary {
            min: s.min,
            max: s.max,
            mean: s.mean,
            clamped,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct MeshReport {
    pub index: usize,
    pub name: Option<String>,
    pub primitives: usize,
    pub triangles: usize,
    pub edges: EdgeTotals,
    pub radius: RadiusSummary,
}

/// The report `inspect` prints; `--json` prints it as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub file: String,
    /// True when the figures come from a stored annotation; false when the
    /// file is not annotated and they were computed with default settings.
    pub annotated: bool,
    pub meshes: Vec<MeshReport>,
    pub triangles: usize,
    /// Whole-file totals.
    pub edges: EdgeTotals,
    pub radius: RadiusSummary,
    pub warnings: Vec<String>,
}

/// Build the report for a loaded file: from its stored annotation when it
/// has one, else from an in-memory annotation with default options.
pub fn inspect(loaded: &Loaded) -> Result<Report> {
    let doc = &loaded.document;
    let mut meshes = Vec::new();
    let stored = read_stored(doc)?;
    let annotated = stored.is_some();
    let mut all_radii = Vec::new();
    let mut clamped_total = 0;
    if let Some(stored) = stored {
        for mesh in &loaded.meshes {
            let s = stored.iter().find(|s| s.mesh == mesh.index);
            let (edges, radius) = match s {
                Some(s) => {
                    let radii: Vec<f64> = s.edges.iter().map(|e| e.radius as f64).collect();
                    all_radii.extend(&radii);
                    clamped_total += s.count("clamped");
                    (
                        EdgeTotals {
                            convex: s.count("convex"),
                            concave: s.count("concave"),
                            boundary: s.count("boundary"),
                            non_manifold: s.count("non_manifold"),
                            smooth_shaded: s.count("smooth_shaded"),
                        },
                        RadiusSummary::new(radius_stats(radii.into_iter()), s.count("clamped")),
                    )
                }
                None => (
                    EdgeTotals::default(),
                    RadiusSummary::new(RadiusStats::default(), 0),
                ),
            };
            meshes.push(MeshReport {
                index: mesh.index,
                name: mesh.name.clone(),
                primitives: mesh.primitives.len(),
                triangles: mesh.triangles.len(),
                edges,
                radius,
            });
        }
    } else {
        let annotation = annotate(loaded, &AnnotateOptions::default())?;
        for (m, mesh) in annotation.meshes.iter().zip(&loaded.meshes) {
            all_radii.extend(m.edges.iter().map(|e| e.radius as f64));
            clamped_total += m.clamped;
            meshes.push(MeshReport {
                index: m.mesh,
                name: m.name.clone(),
                primitives: mesh.primitives.len(),
                triangles: m.triangles,
                edges: EdgeTotals {
                    convex: m.counts.convex,
                    concave: m.counts.concave,
                    boundary: m.counts.boundary,
                    non_manifold: m.counts.non_manifold,
                    smooth_shaded: m.counts.smooth_shaded,
                },
                radius: RadiusSummary::new(m.radius_stats(), m.clamped),
            });
        }
    }
    let mut edges = EdgeTotals::default();
    for m in &meshes {
        edges.convex += m.edges.convex;
        edges.concave += m.edges.concave;
        edges.boundary += m.edges.boundary;
        edges.non_manifold += m.edges.non_manifold;
        edges.smooth_shaded += m.edges.smooth_shaded;
    }
    Ok(Report {
        file: doc.file.display().to_string(),
        annotated,
        triangles: meshes.iter().map(|m| m.triangles).sum(),
        meshes,
        edges,
        radius: RadiusSummary::new(radius_stats(all_radii.into_iter()), clamped_total),
        warnings: loaded.warnings.clone(),
    })
}

/// The report as text for a terminal.
pub fn format_report(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "{}", r.file);
    if !r.annotated {
        let _ = writeln!(s, "  not annotated: edge figures computed with the default settings (30°, radius 0.5% of the bbox diagonal)");
    }
    let _ = writeln!(
        s,
        "  {} mesh(es), {} triangles; edges: {} convex, {} concave, {} boundary, {} non-manifold, {} smooth-shaded (not features)",
        r.meshes.len(),
        r.triangles,
        r.edges.convex,
        r.edges.concave,
        r.edges.boundary,
        r.edges.non_manifold,
        r.edges.smooth_shaded
    );
    let _ = writeln!(
        s,
        "  fillet radius: min {:.6} max {:.6} mean {:.6} (mesh units), {} clamped to fit",
        r.radius.min, r.radius.max, r.radius.mean, r.radius.clamped
    );
    for m in &r.meshes {
        let _ = writeln!(
            s,
            "  mesh {} {:<16} {:>9} tris  convex {:>6}  concave {:>6}  boundary {:>6}  non-manifold {:>4}  r {:.6}..{:.6}",
            m.index,
            m.name.as_deref().map(|n| format!("'{n}'")).unwrap_or_else(|| "-".into()),
            m.triangles,
            m.edges.convex,
            m.edges.concave,
            m.edges.boundary,
            m.edges.non_manifold,
            m.radius.min,
            m.radius.max
        );
    }
    s
}
