//! Stage 5, annotate: weld, detect and fit fillets for every mesh of a
//! loaded document, producing the per-edge records the writer stores.

use glam::Vec3;
use serde_json::value::RawValue;

use crate::edges::{self, DetectOptions, EdgeCounts, EdgeKind};
use crate::error::{Error, Result};
use crate::fillet;
use crate::load::{walk_scenes, Loaded};
use crate::weld;

/// The extras key (on a node, mesh or material) through which a CAD
/// pipeline sets the fillet radius, in mesh units. It overrides the
/// command-line radius; material beats mesh beats node.
pub const RADIUS_EXTRAS_KEY: &str = "edgeflux_radius";

/// How the default fillet radius is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RadiusSpec {
    /// An absolute radius in mesh units.
    Absolute(f64),
    /// A fraction of the mesh's bounding-box diagonal.
    Relative(f64),
}

/// Default radius: 0.5% of the mesh's bounding-box diagonal, about a 0.4 mm
/// edge break on a 50 mm part.
pub const DEFAULT_RELATIVE_RADIUS: f64 = 0.005;

/// Options for [`annotate`].
#[derive(Clone, Debug)]
pub struct AnnotateOptions {
    /// Feature-edge threshold in degrees (exclusive), default 30.
    pub angle_deg: f64,
    /// Default fillet radius, default [`DEFAULT_RELATIVE_RADIUS`] relative.
    pub radius: RadiusSpec,
    /// Weld tolerance in mesh units; `None` means
    /// [`weld::DEFAULT_RELATIVE_TOLERANCE`] × the mesh's bounding-box diagonal.
    pub weld: Option<f64>,
    /// Respect the file's shading normals: an edge across which they are
    /// shared (smooth-shaded) is no feature, whatever its angle. Default
    /// true; it needs the normals loaded ([`crate::ReadOptions::normals`]).
    pub use_normals: bool,
}

impl Default for AnnotateOptions {
    fn default() -> Self {
        AnnotateOptions {
            angle_deg: 30.0,
            radius: RadiusSpec::Relative(DEFAULT_RELATIVE_RADIUS),
            weld: None,
            use_normals: true,
        }
    }
}

impl AnnotateOptions {
    /// Refuse values that make no sense, with the option's name.
    pub fn validate(&self) -> Result<()> {
        if !(self.angle_deg.is_finite() && self.angle_deg >= 0.0 && self.angle_deg < 180.0) {
            return Err(Error::Options(format!(
                "--angle {} must be in [0, 180) degrees",
                self.angle_deg
            )));
        }
        match self.radius {
            RadiusSpec::Absolute(r) if !(r.is_finite() && r >= 0.0) => {
                return Err(Error::Options(format!(
                    "--radius {r} must be a finite length >= 0"
                )))
            }
            RadiusSpec::Relative(f) if !(f.is_finite() && (0.0..=1.0).contains(&f)) => {
                return Err(Error::Options(format!(
                    "--radius-rel {f} must be in [0, 1]"
                )))
            }
            _ => {}
        }
        if let Some(w) = self.weld {
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::Options(format!(
                    "--weld {w} must be a finite length >= 0"
                )));
            }
        }
        Ok(())
    }
}

/// Per-edge flag bits stored in the `flags` accessor.
pub mod flags {
    /// The edge is concave (a cove once filleted); otherwise convex.
    pub const CONCAVE: u8 = 1;
    /// The radius was reduced to fit the adjacent faces.
    pub const CLAMPED: u8 = 2;
    /// The radius came from the input's extras.
    pub const FROM_EXTRAS: u8 = 4;
    /// The two faces disagree on winding; convexity is a guess.
    pub const INCONSISTENT_WINDING: u8 = 8;
}

/// One filleted feature edge, as stored (see the schema in `schema/`).
#[derive(Clone, Debug, PartialEq)]
pub struct AnnotatedEdge {
    pub p0: Vec3,
    pub p1: Vec3,
    pub normal_a: Vec3,
    pub normal_b: Vec3,
    /// Fillet radius in mesh units, after clamping.
    pub radius: f32,
    /// Angular extent [φ0, φ1] of the fillet's normals in the edge frame.
    pub phi: [f32; 2],
    pub flags: u8,
    /// Mesh triangle indices of faces A and B.
    pub faces: [u32; 2],
}

/// Summary of radii over a set of edges.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RadiusStats {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
}

/// Annotation of one mesh.
#[derive(Clone, Debug)]
pub struct MeshAnnotation {
    pub mesh: usize,
    pub name: Option<String>,
    pub triangles: usize,
    pub welded_vertices: usize,
    pub weld_tolerance: f64,
    /// Whether the file's shading normals took part in finding the edges
    /// (asked for, and present on every primitive of the mesh).
    pub shading_normals: bool,
    /// The radius requested for edges without extras.
    pub default_radius: f64,
    pub counts: EdgeCounts,
    pub clamped: usize,
    pub edges: Vec<AnnotatedEdge>,
}

impl MeshAnnotation {
    /// Min, max and mean radius of the stored edges (zeros when none).
    pub fn radius_stats(&self) -> RadiusStats {
        radius_stats(self.edges.iter().map(|e| e.radius as f64))
    }
}

/// Min, max and mean of a set of radii (zeros when empty).
pub fn radius_stats(radii: impl Iterator<Item = f64>) -> RadiusStats {
    let (mut min, mut max, mut sum, mut n) = (f64::INFINITY, 0.0f64, 0.0, 0usize);
    for r in radii {
        min = min.min(r);
        max = max.max(r);
        sum += r;
        n += 1;
    }
    if n == 0 {
        return RadiusStats::default();
    }
    RadiusStats {
        min,
        max,
        mean: sum / n as f64,
    }
}

/// The annotation of a whole document.
#[derive(Clone, Debug)]
pub struct Annotation {
    pub options: AnnotateOptions,
    pub meshes: Vec<MeshAnnotation>,
}

impl Annotation {
    pub fn counts(&self) -> EdgeCounts {
        let mut total = EdgeCounts::default();
        for m in &self.meshes {
            total.add(&m.counts);
        }
        total
    }
    pub fn clamped(&self) -> usize {
        self.meshes.iter().map(|m| m.clamped).sum()
    }

    /// A warning for each mesh where most of the edges given the default
    /// radius (no radius in the extras) had it reduced to fit their faces:
    /// the default is then too large for the mesh's parts (a relative
    /// radius over an assembly merged into one mesh is taken from the whole
    /// assembly's diagonal), and every such fillet came out as wide as its
    /// faces allow rather than as the radius asked.
    pub fn radius_warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for m in &self.meshes {
            let by_default = m.edges.iter().filter(|e| e.flags & flags::FROM_EXTRAS == 0);
            let (given, clamped) = by_default.fold((0usize, 0usize), |(n, c), e| {
                (n + 1, c + usize::from(e.flags & flags::CLAMPED != 0))
            });
            if given == 0 || 2 * clamped <= given {
                continue;
            }
            let asked = match self.options.radius {
                RadiusSpec::Relative(f) => format!(
                    "the default radius, {f} × the mesh's bounding-box diagonal = {:.4e},",
                    m.default_radius
                ),
                RadiusSpec::Absolute(r) => format!("--radius {r}"),
            };
            let name = m
                .name
                .as_deref()
                .map(|n| format!(" '{n}'"))
                .unwrap_or_default();
            out.push(format!(
                "meshes[{}]{name}: {clamped} of {given} fillets were made narrower to fit their faces: \
                 {asked} is too large for its parts, so those fillets are as wide as the faces allow; \
                 give --radius in mesh units for one edge break everywhere (glTF's unit is the metre: \
                 a machined edge break is about 0.0002 to 0.0005)",
                m.mesh
            ));
        }
        out
    }
}

/// Read `extras.edgeflux_radius` from an object's extras, if present.
fn extras_radius(
    doc: &crate::load::Document,
    extras: &Option<Box<RawValue>>,
    path: &str,
) -> Result<Option<f64>> {
    let Some(raw) = extras else { return Ok(None) };
    let Ok(serde_json::Value::Object(map)) = serde_json::from_str::<serde_json::Value>(raw.get())
    else {
        return Ok(None);
    };
    match map.get(RADIUS_EXTRAS_KEY) {
        None => Ok(None),
        Some(v) => match v.as_f64() {
            Some(r) if r.is_finite() && r >= 0.0 => Ok(Some(r)),
            _ => Err(doc.invalid(
                &format!("{path}.extras.{RADIUS_EXTRAS_KEY}"),
                format!("must be a length >= 0 in mesh units, found {v}"),
            )),
        },
    }
}

/// Annotate every mesh of `loaded`.
///
/// For each mesh: weld by position, detect feature edges at
/// `options.angle_deg`, then give each edge the radius from the extras
/// (material, else mesh, else node) or `options.radius`, clamped to fit.
pub fn annotate(loaded: &Loaded, options: &AnnotateOptions) -> Result<Annotation> {
    options.validate()?;
    let doc = &loaded.document;
    // Radii set on nodes apply to the meshes they place (the smallest wins
    // when several nodes place one mesh).
    let mut node_radius: Vec<Option<f64>> = vec![None; doc.root.meshes.len()];
    for instance in walk_scenes(doc)? {
        let node = &doc.root.nodes[instance.node];
        if let Some(r) = extras_radius(doc, &node.extras, &format!("nodes[{}]", instance.node))? {
            let slot = &mut node_radius[instance.mesh];
            *slot = Some(slot.map_or(r, |s: f64| s.min(r)));
        }
    }
    let material_radius = doc
        .root
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| extras_radius(doc, &m.extras, &format!("materials[{i}]")))
        .collect::<Result<Vec<_>>>()?;

    let mut meshes = Vec::with_capacity(loaded.meshes.len());
    for mesh in &loaded.meshes {
        let mesh_radius = extras_radius(
            doc,
            &doc.root.meshes[mesh.index].extras,
            &format!("meshes[{}]", mesh.index),
        )?;
        let diagonal =
            weld::bounds(&mesh.positions).map_or(0.0, |(lo, hi)| (hi - lo).as_dvec3().length());
        let tolerance = options
            .weld
            .unwrap_or(weld::DEFAULT_RELATIVE_TOLERANCE * diagonal);
        let default_radius = match options.radius {
            RadiusSpec::Absolute(r) => r,
            RadiusSpec::Relative(f) => f * diagonal,
        };
        let welded = weld::weld(&mesh.positions, tolerance);
        let triangles: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|v| welded.remap[v as usize]))
            .collect();
        let welded_vertices = welded.positions.len();
        let shading = mesh
            .normals
            .as_deref()
            .filter(|_| options.use_normals)
            .map(|normals| edges::CornerNormals {
                triangles: &mesh.triangles,
                normals,
            });
        let shading_normals = shading.is_some();
        let detected = edges::detect_shaded(
            welded.positions,
            triangles,
            shading,
            &DetectOptions {
                angle_deg: options.angle_deg,
                degenerate_height: tolerance,
            },
        );
        // Material of each triangle, through its primitive.
        let material_of = |face: u32| -> Option<usize> {
            mesh.primitives
                .iter()
                .find(|p| face >= p.first_triangle && face < p.first_triangle + p.triangle_count)
                .and_then(|p| p.material)
        };
        let base_radius = mesh_radius.or(node_radius[mesh.index]);
        let mut clamped = 0;
        let mut out = Vec::with_capacity(detected.edges.len());
        for edge in &detected.edges {
            let from_materials = edge
                .faces
                .iter()
                .filter_map(|&f| {
                    material_of(f).and_then(|m| material_radius.get(m).copied().flatten())
                })
                .reduce(f64::min);
            let from_extras = from_materials.or(base_radius);
            let requested = from_extras.unwrap_or(default_radius);
            let fit = fillet::fit(&detected.topology, edge, requested);
            let mut bits = 0u8;
            if edge.kind == EdgeKind::Concave {
                bits |= flags::CONCAVE;
            }
            if fit.clamped {
                bits |= flags::CLAMPED;
                clamped += 1;
            }
            if from_extras.is_some() {
                bits |= flags::FROM_EXTRAS;
            }
            if edge.inconsistent_winding {
                bits |= flags::INCONSISTENT_WINDING;
            }
            let pos = |v: u32| detected.topology.positions[v as usize];
            out.push(AnnotatedEdge {
                p0: pos(edge.vertices[0]),
                p1: pos(edge.vertices[1]),
                normal_a: edge.normal_a,
                normal_b: edge.normal_b,
                radius: fit.radius as f32,
                phi: [0.0, edge.angle as f32],
                flags: bits,
                faces: edge.faces,
            });
        }
        meshes.push(MeshAnnotation {
            mesh: mesh.index,
            name: mesh.name.clone(),
            triangles: mesh.triangles.len(),
            welded_vertices,
            weld_tolerance: tolerance,
            shading_normals,
            default_radius,
            counts: detected.counts,
            clamped,
            edges: out,
        });
    }
    Ok(Annotation {
        options: options.clone(),
        meshes,
    })
}
