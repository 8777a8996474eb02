//! The scene to render, in world space: triangles with their materials,
//! the camera, the lights, and the annotated edges of every mesh instance.
//!
//! Conventions follow what Blender's glTF importer gives Cycles (physics
//! notes §4), so that our values equal Cycles' for the same file:
//! - cameras: `yfov` is the vertical field of view whatever the aspect
//!   ratio (sensor fit vertical); orthographic `ymag` is the half height;
//! - point and spot lights of c candela have intensity I = c/683 W/sr
//!   times their colour; a directional light of c lux gives c/683 W/m²;
//! - a spot of outer cone angle o and inner cone angle i is masked by
//!   smoothstep((cos a − cos o) / ((1 − cos o)(1 − i/o)));
//! - `range` is ignored, as the importer does.

use glam::{DMat3, DMat4, DVec3, Mat4, Vec3};
use rayon::prelude::*;
use serde_json::Value;

use super::texture::{
    load_textures, vertex_colour_as_stored, MaterialTextures, Texture, TextureRef, Textures,
};
use crate::annotate::AnnotatedEdge;
use crate::error::{Error, Result};
use crate::load::{walk_nodes, Document, Loaded, PrimitiveRange};
use crate::shade::principled::{Material, Surface, IOR};
use crate::stored::StoredMesh;

/// Lumens per watt of Blender's importer conversion.
const LM_PER_W: f64 = 683.0;

/// The camera's projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians.
    Perspective { yfov: f64 },
    /// Half the view's height in world units.
    Orthographic { ymag: f64 },
}

/// A pinhole or orthographic camera over a `width × height` pixel image,
/// pixel (0, 0) at the top left, pixel centres at half-integers.
#[derive(Clone, Debug)]
pub struct Camera {
    pub name: String,
    pub eye: DVec3,
    /// Orthonormal basis: the camera looks along −`back`.
    pub right: DVec3,
    pub up: DVec3,
    pub back: DVec3,
    pub projection: Projection,
    pub znear: f64,
    pub width: usize,
    pub height: usize,
    /// [`Camera::scale_of`] the projection and height, kept because every
    /// projection needs it (a tangent per point was 6% of the edge pass).
    /// A camera is not changed once built.
    pixel_scale: f64,
}

impl Camera {
    /// The default view of the box [lo, hi]: its bounding sphere framed
    /// from DEFAULT_VIEW with DEFAULT_YFOV.
    pub fn default_view(lo: DVec3, hi: DVec3, width: usize, height: usize) -> Camera {
        let centre = (lo + hi) / 2.0;
        let radius = ((hi - lo).length() / 2.0).max(1e-9);
        let dir = DVec3::from_array(DEFAULT_VIEW).normalize();
        let distance = radius / (DEFAULT_YFOV / 2.0).sin() * 1.05;
        let back = dir;
        let right = DVec3::Y.cross(back).try_normalize().unwrap_or(DVec3::X);
        let up = back.cross(right);
        Camera {
            name: "default".into(),
            eye: centre + dir * distance,
            right,
            up,
            back,
            projection: Projection::Perspective { yfov: DEFAULT_YFOV },
            znear: distance * 1e-3,
            width,
            height,
            pixel_scale: Camera::scale_of(Projection::Perspective { yfov: DEFAULT_YFOV }, height),
        }
    }

    /// Pixels per unit of image-plane coordinate: the focal length in
    /// pixels (perspective) or pixels per world unit (orthographic).
    pub fn scale(&self) -> f64 {
        self.pixel_scale
    }

    /// [`Camera::scale`] of a camera with this projection and image height.
    pub fn scale_of(projection: Projection, height: usize) -> f64 {
        let half_h = height as f64 / 2.0;
        match projection {
            Projection::Perspective { yfov } => half_h / (yfov / 2.0).tan(),
            Projection::Orthographic { ymag } => half_h / ymag,
        }
    }

    /// World point → camera space (x right, y up, z = depth in front).
    pub fn to_camera(&self, p: DVec3) -> DVec3 {
        let q = p - self.eye;
        DVec3::new(q.dot(self.right), q.dot(self.up), -q.dot(self.back))
    }

    /// Camera space → pixel coordinates (x, y) and depth; `None` behind the
    /// near plane.
    pub fn project_camera(&self, c: DVec3) -> Option<(f64, f64, f64)> {
        if c.z < self.znear {
            return None;
        }
        let s = self.scale();
        let (cx, cy) = (self.width as f64 / 2.0, self.height as f64 / 2.0);
        Some(match self.projection {
            Projection::Perspective { .. } => (cx + s * c.x / c.z, cy - s * c.y / c.z, c.z),
            Projection::Orthographic { .. } => (cx + s * c.x, cy - s * c.y, c.z),
        })
    }

    /// World point → pixel coordinates and depth.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        self.project_camera(self.to_camera(p))
    }

    /// The primary ray through pixel position (x, y): origin and unit
    /// direction.
    pub fn ray(&self, x: f64, y: f64) -> (DVec3, DVec3) {
        let s = self.scale();
        let (u, v) = (
            (x - self.width as f64 / 2.0) / s,
            (self.height as f64 / 2.0 - y) / s,
        );
        match self.projection {
            Projection::Perspective { .. } => (
                self.eye,
                (u * self.right + v * self.up - self.back).normalize(),
            ),
            Projection::Orthographic { .. } => {
                (self.eye + u * self.right + v * self.up, -self.back)
            }
        }
    }

    /// Where the viewer is, as [`Camera::view_direction`] sees it: the
    /// eye, or the fixed direction of an orthographic view.
    pub fn toward(&self) -> Toward {
        match self.projection {
            Projection::Perspective { .. } => Toward::Point(self.eye),
            Projection::Orthographic { .. } => Toward::Parallel(self.back),
        }
    }

    /// Unit direction from world point `p` towards the viewer.
    pub fn view_direction(&self, p: DVec3) -> DVec3 {
        match self.projection {
            Projection::Perspective { .. } => (self.eye - p).normalize(),
            Projection::Orthographic { .. } => self.back,
        }
    }

    /// Pixels² of screen per unit of world area at `p` that faces the
    /// viewer; a surface element dA of normal N covers dA (N·V) times
    /// this. Perspective: dA (N·V)/d² is its solid angle seen from the
    /// eye, and the image plane at focal length f (in pixels) gives a
    /// solid angle dω the area f² dω / cos³γ at angle γ off the axis, so
    /// with z = d cos γ the factor is f² d / z³. Orthographic: s².
    pub fn area_scale(&self, p: DVec3) -> f64 {
        let s = self.scale();
        match self.projection {
            Projection::Perspective { .. } => {
                let q = p - self.eye;
                let z = -q.dot(self.back);
                if z <= 0.0 {
                    return 0.0;
                }
                s * s * q.length() / (z * z * z)
            }
            Projection::Orthographic { .. } => s * s,
        }
    }

    /// The 2×3 Jacobian of the pixel projection at camera-space point `c`,
    /// applied to the world vector `d`.
    pub fn project_vector(&self, c: DVec3, d: DVec3) -> [f64; 2] {
        let s = self.scale();
        let dc = DVec3::new(d.dot(self.right), d.dot(self.up), -d.dot(self.back));
        match self.projection {
            Projection::Perspective { .. } => {
                let iz = 1.0 / c.z;
                [
                    s * (dc.x * iz - c.x * dc.z * iz * iz),
                    -s * (dc.y * iz - c.y * dc.z * iz * iz),
                ]
            }
            Projection::Orthographic { .. } => [s * dc.x, -s * dc.y],
        }
    }
}

/// Where directions towards a light or the viewer point: at a position
/// (seen along P − x from x), or along one unit direction from everywhere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Toward {
    Point(DVec3),
    Parallel(DVec3),
}

/// A light, in Cycles' units.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Radiant intensity per channel (W/sr), at `position`.
    Point {
        position: DVec3,
        intensity: [f64; 3],
    },
    /// A point light masked to a cone around `direction` (unit, the way
    /// the light points).
    Spot {
        position: DVec3,
        direction: DVec3,
        intensity: [f64; 3],
        cos_outer: f64,
        /// (1 − cos outer) × blend; 0 for a hard edge.
        smooth: f64,
    },
    /// Irradiance per channel (W/m²) on a surface facing the light, which
    /// shines along `direction`.
    Sun {
        direction: DVec3,
        irradiance: [f64; 3],
    },
}

/// Light arriving at a point: unit direction towards the light, distance
/// (infinite for the sun) and irradiance on a surface facing it.
#[derive(Clone, Copy, Debug)]
pub struct Incident {
    pub to_light: DVec3,
    pub distance: f64,
    pub irradiance: [f64; 3],
}

/// 3t² − 2t³ on t clamped to [0, 1].
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Light {
    /// The unit direction from `p` towards the light (the sun's is the
    /// same everywhere), without the irradiance [`Light::incident`] adds.
    pub fn direction_from(&self, p: DVec3) -> Option<DVec3> {
        match self.toward() {
            Toward::Point(position) => (position - p).try_normalize(),
            Toward::Parallel(direction) => Some(direction),
        }
    }

    /// Where [`Light::direction_from`] points.
    pub fn toward(&self) -> Toward {
        match self {
            Light::Point { position, .. } | Light::Spot { position, .. } => {
                Toward::Point(*position)
            }
            Light::Sun { direction, .. } => Toward::Parallel(-*direction),
        }
    }

    /// The light arriving at `p`, or `None` where it sends nothing.
    pub fn incident(&self, p: DVec3) -> Option<Incident> {
        match self {
            Light::Point {
                position,
                intensity,
            } => {
                let d = *position - p;
                let d2 = d.length_squared();
                (d2 > 0.0).then(|| Incident {
                    to_light: d / d2.sqrt(),
                    distance: d2.sqrt(),
                    irradiance: intensity.map(|i| i / d2),
                })
            }
            Light::Spot {
                position,
                direction,
                intensity,
                cos_outer,
                smooth,
            } => {
                let d = *position - p;
                let d2 = d.length_squared();
                if d2 <= 0.0 {
                    return None;
                }
                let to_light = d / d2.sqrt();
                let cos_a = -to_light.dot(*direction);
                if cos_a <= *cos_outer {
                    return None;
                }
                let mask = if *smooth > 0.0 {
                    smoothstep((cos_a - cos_outer) / smooth)
                } else {
                    1.0
                };
                Some(Incident {
                    to_light,
                    distance: d2.sqrt(),
                    irradiance: intensity.map(|i| i * mask / d2),
                })
            }
            Light::Sun {
                direction,
                irradiance,
            } => Some(Incident {
                to_light: -*direction,
                distance: f64::INFINITY,
                irradiance: *irradiance,
            }),
        }
    }
}

/// An annotated feature edge in world space, with the fillet it stands for.
#[derive(Clone, Debug)]
pub struct WorldEdge {
    /// Number in the edge-id AOV: k + 1 for annotated edge k, counted over
    /// the annotated meshes in document order (as the reference masks).
    pub id: u32,
    pub p0: DVec3,
    pub p1: DVec3,
    /// The edge frame: U = nA, W ⟂ U in the plane of nA and nB with
    /// N(φ1) = nB; φ ∈ `phi`.
    pub u: DVec3,
    pub w: DVec3,
    pub phi: [f64; 2],
    pub radius: f64,
    pub concave: bool,
    /// Global triangle ids of faces A and B.
    pub faces: [u32; 2],
    pub material: u32,
    /// The file's material, when it has textures: `material` is then its
    /// mean over the edge's midpoint, and the edge pass reads the
    /// textures along the edge ([`Scene::edge_material_at`]).
    pub textured_material: Option<u32>,
    /// Shading normals of faces A and B at P0 and at P1 (`[[nA, nB] at
    /// P0, [nA, nB] at P1]`): the file's vertex normals where it has them,
    /// else the flat face normals. Beside a smooth-shaded face (a turned
    /// part's side) they differ along the edge, and the fillet's shading
    /// sweep follows them, as a bevel of a smooth-shaded mesh does.
    pub shading: [[DVec3; 2]; 2],
}

/// Everything the passes need.
pub struct Scene {
    pub positions: Vec<Vec3>,
    /// Per-vertex world normals, or empty for a vertex of a mesh without
    /// normals (flat faces).
    pub normals: Vec<Option<Vec3>>,
    pub triangles: Vec<[u32; 3]>,
    /// Flat world normal of each triangle (orientation from its winding,
    /// corrected for mirroring transforms).
    pub face_normals: Vec<Vec3>,
    pub tri_material: Vec<u32>,
    pub materials: Vec<Material>,
    /// Each material's textures (none for the materials edgeflux adds).
    pub material_textures: Vec<MaterialTextures>,
    /// The document's textures that materials use; `None` where one could
    /// not be read (warned).
    pub textures: Vec<Option<Texture>>,
    /// Per-vertex texture coordinates of each TEXCOORD set that a texture
    /// reads (empty for the others; zeros where a primitive lacks it).
    pub texcoords: Vec<Vec<[f32; 2]>>,
    /// Per-vertex linear colours (COLOR_0) as Cycles reads them back from
    /// Blender's byte attribute ([`vertex_colour_as_stored`]); white where a
    /// primitive has none, and empty when no primitive has them. Only the
    /// materials marked [`MaterialTextures::vertex_colours`] read them.
    pub colours: Vec<[f32; 3]>,
    pub lights: Vec<Light>,
    pub camera: Camera,
    pub edges: Vec<WorldEdge>,
    /// The closed solids among the mesh instances, whose back faces the
    /// face pass need not rasterise.
    pub solids: super::solids::Solids,
    /// Scene size (bounding-box diagonal), for tolerances.
    pub extent: f64,
    pub warnings: Vec<String>,
    /// True when the lights are the default rig.
    pub default_lights: bool,
}

impl Scene {
    /// The fillets of textured materials: each edge's `material` becomes
    /// the textured one at its midpoint ([`Scene::edge_material_at`]), a
    /// material of its own per distinct value, added after the file's (for
    /// what takes one material per edge: its corner patches and its lobe's
    /// width), and `textured_material` the file's, which the edge pass
    /// reads along the edge.
    fn give_edges_their_textures(&mut self) {
        if !self.material_textures.iter().any(MaterialTextures::any) {
            return;
        }
        let mut edges = std::mem::take(&mut self.edges);
        let mut added: Vec<Material> = Vec::new();
        let mut made: std::collections::HashMap<[u64; 9], u32> = Default::default();
        for e in &mut edges {
            let m = e.material;
            let Some(material) = self.edge_material_at(e, m, 0.5) else {
                continue;
            };
            let key = [
                m as u64,
                material.base_color[0].to_bits(),
                material.base_color[1].to_bits(),
                material.base_color[2].to_bits(),
                material.metallic.to_bits(),
                material.roughness.to_bits(),
                material.emission[0].to_bits(),
                material.emission[1].to_bits(),
                material.emission[2].to_bits(),
            ];
            let first = self.materials.len();
            e.textured_material = Some(m);
            e.material = *made.entry(key).or_insert_with(|| {
                added.push(material);
                (first + added.len() - 1) as u32
            });
        }
        self.materials.extend(added);
        self.edges = edges;
    }

    /// Textured material `m` where the fillet of edge `e` lies at
    /// parameter `t` (P0 + t (P1 − P0)): the mean of its two faces at that
    /// point of the sharp edge (base colour, metallic, roughness and
    /// emission each);
    /// `None` when `m` has no texture.
    pub fn edge_material_at(&self, e: &WorldEdge, m: u32, t: f64) -> Option<Material> {
        let p = e.p0 + (e.p1 - e.p0) * t;
        let mut sides = [Material::default(); 2];
        for (side, &tri) in sides.iter_mut().zip(&e.faces) {
            let [a, b, c] =
                self.triangles[tri as usize].map(|i| self.positions[i as usize].as_dvec3());
            let (u, v) = barycentric(a, b, c, p);
            *side = self.material_at(m as usize, tri, u, v)?;
        }
        let mut material = sides[0];
        for k in 0..3 {
            material.base_color[k] = 0.5 * (sides[0].base_color[k] + sides[1].base_color[k]);
        }
        for k in 0..3 {
            material.emission[k] = 0.5 * (sides[0].emission[k] + sides[1].emission[k]);
        }
        material.metallic = 0.5 * (sides[0].metallic + sides[1].metallic);
        material.roughness = 0.5 * (sides[0].roughness + sides[1].roughness);
        Some(material)
    }

    /// Textured material `m` on face `side` (0 for A, 1 for B) of edge `e`
    /// where point `x` projects onto that face's plane; `None` when `m` has
    /// no texture.
    pub fn side_material_at(
        &self,
        e: &WorldEdge,
        m: u32,
        side: usize,
        x: DVec3,
    ) -> Option<Material> {
        self.material_at_point(m, e.faces[side], x)
    }

    /// Varying material `m` on triangle `tri` where point `x` projects onto
    /// its plane; `None` when `m` does not vary.
    pub fn material_at_point(&self, m: u32, tri: u32, x: DVec3) -> Option<Material> {
        let [a, b, c] = self.triangles[tri as usize].map(|i| self.positions[i as usize].as_dvec3());
        let (u, v) = barycentric(a, b, c, x);
        self.material_at(m as usize, tri, u, v)
    }

    /// How many texels of `m`'s textures edge `e` runs across (the larger
    /// of its two faces' counts, in each texture the sum over u and v),
    /// for the edge pass's nodes along it.
    pub fn texels_along(&self, e: &WorldEdge, m: u32) -> f64 {
        let Some(textures) = self.material_textures.get(m as usize) else {
            return 0.0;
        };
        // Vertex colours are linear over each face: one "texel".
        let mut most = if textures.vertex_colours { 1.0f64 } else { 0.0 };
        for r in textures.slots().flatten() {
            let (Some(texture), Some(uvs)) = (
                self.textures[r.texture].as_ref(),
                self.texcoords.get(r.texcoord).filter(|t| !t.is_empty()),
            ) else {
                continue;
            };
            let (w, h) = texture.size();
            for &tri in &e.faces {
                let [a, b, c] =
                    self.triangles[tri as usize].map(|i| self.positions[i as usize].as_dvec3());
                let uv = |p: DVec3| {
                    let (u, v) = barycentric(a, b, c, p);
                    texcoord_at(&r, uvs, self.triangles[tri as usize], u, v)
                };
                let (s, f) = (uv(e.p0), uv(e.p1));
                most = most.max((f[0] - s[0]).abs() * w as f64 + (f[1] - s[1]).abs() * h as f64);
            }
        }
        most
    }

    /// Material `m` at barycentric (u, v) of triangle `tri` (weights
    /// 1 − u − v, u, v of its corners), its textures and vertex colours
    /// read there and multiplied with its factors as Blender's importer
    /// wires them; `None` when `m` varies with neither.
    #[inline]
    pub fn material_at(&self, m: usize, tri: u32, u: f64, v: f64) -> Option<Material> {
        let textures = self.material_textures.get(m)?;
        if !textures.any() {
            return None;
        }
        let corners = self.triangles[tri as usize];
        let read = |r: &Option<TextureRef>| -> Option<[f64; 4]> {
            let r = (*r)?;
            let texture = self.textures[r.texture].as_ref()?;
            let uvs = self.texcoords.get(r.texcoord).filter(|t| !t.is_empty())?;
            Some(texture.sample(texcoord_at(&r, uvs, corners, u, v)))
        };
        let mut material = self.materials[m];
        if let Some(c) = read(&textures.base_color) {
            for (k, b) in material.base_color.iter_mut().enumerate() {
                *b *= c[k];
            }
        }
        if let Some(t) = read(&textures.metallic_roughness) {
            material.roughness *= t[1];
            material.metallic *= t[2];
        }
        if let Some(e) = read(&textures.emissive) {
            for (k, emission) in material.emission.iter_mut().enumerate() {
                *emission *= e[k];
            }
        }
        if textures.vertex_colours && !self.colours.is_empty() {
            // Interpolated linearly, as Cycles interpolates the decoded
            // corner colours.
            let [a, b, c] = corners.map(|i| self.colours[i as usize]);
            for (k, base) in material.base_color.iter_mut().enumerate() {
                *base *= (1.0 - u - v) * a[k] as f64 + u * b[k] as f64 + v * c[k] as f64;
            }
        }
        Some(material)
    }

    /// Whether triangle `tri` lies in the plane through `point` of unit
    /// normal `normal`, facing either way: its normal within 1e-6 in
    /// cosine of ±`normal` (about 0.08°, the normals being float32) and
    /// its first corner within 1e-6 of the scene's size off the plane.
    /// Another piece of a flat face passes.
    pub fn in_plane(&self, tri: u32, normal: DVec3, point: DVec3) -> bool {
        let n = self.face_normals[tri as usize].as_dvec3();
        let p = self.positions[self.triangles[tri as usize][0] as usize].as_dvec3();
        n.dot(normal).abs() > 1.0 - 1e-6 && (p - point).dot(normal).abs() <= 1e-6 * self.extent
    }
}

/// How to pick the camera.
#[derive(Clone, Debug, Default)]
pub enum CameraChoice {
    /// The first camera of the default scene, else a default view.
    #[default]
    First,
    /// A camera node, by its index among the scene's camera nodes.
    Index(usize),
    /// A camera node or camera by name.
    Name(String),
}

/// View direction (towards the camera) of the default camera, as the
/// fixture scenes: front-right-top.
pub const DEFAULT_VIEW: [f64; 3] = [1.0, 0.9, 1.4];
/// Vertical field of view of the default camera, radians (40°).
pub const DEFAULT_YFOV: f64 = 0.698_131_700_797_731_8;

fn mat3_of(m: &Mat4) -> DMat3 {
    DMat3::from_mat4(m.as_dmat4())
}

fn rgb(v: Option<&Value>, default: [f64; 3]) -> [f64; 3] {
    match v.and_then(Value::as_array) {
        Some(a) if a.len() >= 3 => {
            let c = |i: usize| a[i].as_f64().unwrap_or(default[i]);
            [c(0), c(1), c(2)]
        }
        _ => default,
    }
}

/// A warning for a material that Cycles renders transparent and edgeflux
/// renders opaque: alphaMode BLEND with an alpha below 1 or a base colour
/// texture (whose alpha the importer wires to the Alpha input), or MASK
/// with either (the importer then clips the alpha at alphaCutoff; below
/// it, the surface vanishes).
fn alpha_warning(m: &Value, i: usize, warnings: &mut Vec<String>) {
    let mode = m
        .get("alphaMode")
        .and_then(Value::as_str)
        .unwrap_or("OPAQUE");
    if mode == "OPAQUE" {
        return;
    }
    let pbr = m.get("pbrMetallicRoughness");
    let alpha = pbr
        .and_then(|p| p.get("baseColorFactor"))
        .and_then(|c| c.get(3))
        .and_then(Value::as_f64)
        .unwrap_or(1.0);
    let textured = pbr.and_then(|p| p.get("baseColorTexture")).is_some();
    let cutoff = m.get("alphaCutoff").and_then(Value::as_f64).unwrap_or(0.5);
    let transparent = match mode {
        "MASK" => textured || alpha < cutoff,
        _ => textured || alpha < 1.0,
    };
    if transparent {
        warnings.push(format!(
            "materials[{i}].alphaMode: {mode} (alpha {alpha}{}): transparency is not rendered; shaded opaque",
            if textured { ", and the base colour texture's" } else { "" }
        ));
    }
}

/// The dielectric layer's IOR under KHR_materials_specular's
/// `specularFactor` k. Blender's importer sets the Principled BSDF's
/// Specular IOR Level to k/2, and Cycles then scales the layer's F0 by
/// twice the level and takes the IOR of that F0 (`svm_node_closure_bsdf`):
/// F0 = ((η − 1)/(η + 1))² k, η' = (1 + √F0)/(1 − √F0). Its white
/// specularColorFactor tint leaves the layer as it is; another tint, and
/// the extension's textures, are reported and not rendered.
fn specular_ior(ext: &Value, ior: f64, i: usize, warnings: &mut Vec<String>) -> f64 {
    let here = format!("materials[{i}].extensions.KHR_materials_specular");
    for texture in ["specularTexture", "specularColorTexture"] {
        if ext.get(texture).is_some() {
            warnings.push(format!("{here}.{texture}: not rendered yet; ignored"));
        }
    }
    let tint = rgb(ext.get("specularColorFactor"), [1.0; 3]);
    if tint != [1.0; 3] {
        warnings.push(format!(
            "{here}.specularColorFactor: the tint {tint:?} is not rendered yet; the layer is untinted"
        ));
    }
    let factor = match ext.get("specularFactor") {
        None => return ior,
        Some(v) => match v.as_f64() {
            Some(k) if k >= 0.0 => k,
            _ => {
                warnings.push(format!(
                    "{here}.specularFactor: {v} is not a factor of 0 or more; using 1"
                ));
                return ior;
            }
        },
    };
    if factor == 1.0 {
        return ior;
    }
    let f0 = ((ior - 1.0) / (ior + 1.0)).powi(2) * factor;
    let root = f0.sqrt();
    let adjusted = if root < 1.0 {
        (1.0 + root) / (1.0 - root)
    } else {
        f64::INFINITY
    };
    if adjusted > 10.0 {
        warnings.push(format!(
            "{here}.specularFactor: {factor} makes an F0 of {f0:.3}, past the IOR of 10 that we render; using 10"
        ));
        return 10.0;
    }
    adjusted
}

fn materials(loaded: &Loaded, warnings: &mut Vec<String>) -> Vec<Material> {
    let json = &loaded.document.json;
    let list = json
        .get("materials")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut out = Vec::new();
    for (i, m) in list.iter().enumerate() {
        let pbr = m.get("pbrMetallicRoughness");
        let f = |key: &str, d: f64| {
            pbr.and_then(|p| p.get(key))
                .and_then(Value::as_f64)
                .unwrap_or(d)
        };
        let base = rgb(pbr.and_then(|p| p.get("baseColorFactor")), [1.0; 3]);
        // occlusionTexture is ignored, as in Cycles: the importer wires it
        // to its glTF Material Output group, which no shader reads.
        if m.get("normalTexture").is_some() {
            warnings.push(format!(
                "materials[{i}].normalTexture: normal maps are not rendered yet; ignored"
            ));
        }
        alpha_warning(m, i, warnings);
        // Blender's importer sets the emission's strength to
        // KHR_materials_emissive_strength's emissiveStrength (default 1).
        let strength = m
            .pointer("/extensions/KHR_materials_emissive_strength/emissiveStrength")
            .and_then(Value::as_f64)
            .unwrap_or(1.0);
        // Blender's importer sets the Principled BSDF's IOR to
        // KHR_materials_ior's `ior` (default 1.5).
        let ior = match m.pointer("/extensions/KHR_materials_ior/ior") {
            None => IOR,
            Some(v) => match v.as_f64() {
                Some(ior) if (1.0..=10.0).contains(&ior) => ior,
                _ => {
                    warnings.push(format!(
                        "materials[{i}].extensions.KHR_materials_ior.ior: {v} is not an IOR from 1 to 10 that we render; using {IOR}"
                    ));
                    IOR
                }
            },
        };
        let ior = match m.pointer("/extensions/KHR_materials_specular") {
            Some(ext) => specular_ior(ext, ior, i, warnings),
            None => ior,
        };
        if let Some(exts) = m.get("extensions").and_then(Value::as_object) {
            for name in exts.keys() {
                if ![
                    "KHR_materials_emissive_strength",
                    "KHR_materials_ior",
                    "KHR_materials_specular",
                ]
                .contains(&name.as_str())
                {
                    warnings.push(format!(
                        "materials[{i}].extensions.{name}: not rendered yet; shaded by its pbrMetallicRoughness factors alone"
                    ));
                }
            }
        }
        out.push(Material {
            base_color: base,
            metallic: f("metallicFactor", 1.0),
            roughness: f("roughnessFactor", 1.0),
            emission: rgb(m.get("emissiveFactor"), [0.0; 3]).map(|e| e * strength),
            surface: Surface::Principled,
            ior,
        });
    }
    out
}

fn lights(loaded: &Loaded, nodes: &[(usize, Mat4)]) -> Vec<Light> {
    let json = &loaded.document.json;
    let defs = json
        .pointer("/extensions/KHR_lights_punctual/lights")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut out = Vec::new();
    for &(n, world) in nodes {
        let Some(index) = json
            .pointer(&format!("/nodes/{n}/extensions/KHR_lights_punctual/light"))
            .and_then(Value::as_u64)
        else {
            continue;
        };
        let Some(def) = defs.get(index as usize) else {
            continue;
        };
        let w = world.as_dmat4();
        let position = w.transform_point3(DVec3::ZERO);
        let direction = w
            .transform_vector3(DVec3::NEG_Z)
            .try_normalize()
            .unwrap_or(DVec3::NEG_Z);
        let colour = rgb(def.get("color"), [1.0; 3]);
        let value = def.get("intensity").and_then(Value::as_f64).unwrap_or(1.0) / LM_PER_W;
        let power = colour.map(|c| c * value);
        match def.get("type").and_then(Value::as_str) {
            Some("point") => out.push(Light::Point {
                position,
                intensity: power,
            }),
            Some("spot") => {
                let spot = def.get("spot");
                let get = |k: &str, d: f64| {
                    spot.and_then(|s| s.get(k))
                        .and_then(Value::as_f64)
                        .unwrap_or(d)
                };
                let outer = get("outerConeAngle", std::f64::consts::FRAC_PI_4);
                let inner = get("innerConeAngle", 0.0);
                let blend = if outer > 0.0 {
                    (1.0 - inner / outer).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                out.push(Light::Spot {
                    position,
                    direction,
                    intensity: power,
                    cos_outer: outer.cos(),
                    smooth: (1.0 - outer.cos()) * blend,
                });
            }
            Some("directional") => out.push(Light::Sun {
                direction,
                irradiance: power,
            }),
            _ => {}
        }
    }
    out
}

/// The camera nodes of the scene, in walk order, with their cameras.
fn camera_nodes(loaded: &Loaded, nodes: &[(usize, Mat4)]) -> Vec<(usize, usize, Mat4)> {
    nodes
        .iter()
        .filter_map(|&(n, w)| {
            loaded.document.root.nodes[n]
                .camera
                .map(|c| (n, c.value(), w))
        })
        .filter(|&(_, c, _)| c < loaded.document.root.cameras.len())
        .collect()
}

/// Build the world-space scene of `loaded` for a `width × height` image.
pub fn build(
    loaded: &Loaded,
    stored: Option<&[StoredMesh]>,
    choice: &CameraChoice,
    width: usize,
    height: usize,
) -> Result<Scene> {
    let doc = &loaded.document;
    let file = doc.file.clone();
    let mut warnings = Vec::new();
    let nodes = walk_nodes(doc)?;
    let instances = crate::load::walk_scenes(doc)?;
    let mut materials = materials(loaded, &mut warnings);
    let file_materials = materials.len();
    let Textures {
        textures,
        materials: mut material_textures,
    } = load_textures(doc, &mut warnings);
    material_textures.resize(file_materials, MaterialTextures::default());
    let mut sets_used = Vec::new();
    for t in &mut material_textures {
        // A texture that could not be read leaves its slot to the factor.
        for slot in [
            &mut t.base_color,
            &mut t.metallic_roughness,
            &mut t.emissive,
        ] {
            if slot.is_some_and(|r| textures[r.texture].is_none()) {
                *slot = None;
            }
        }
        for set in t.sets() {
            if !sets_used.contains(&set) {
                sets_used.push(set);
            }
        }
    }
    let max_set = sets_used.iter().copied().max().map_or(0, |s| s + 1);
    let mut texcoords: Vec<Vec<[f32; 2]>> = vec![Vec::new(); max_set];
    let mut warned_no_texcoord = false;
    // What Blender gives a primitive without a material: an empty slot,
    // which Cycles shades with its default surface; or, when the primitive
    // has vertex colours, a default Principled BSDF of the colours.
    let no_material = file_materials as u32;
    materials.push(Material::cycles_default_surface());
    let no_material_coloured = no_material + 1;
    materials.push(Material {
        base_color: [1.0; 3],
        metallic: 0.0,
        roughness: 0.5,
        ..Material::default()
    });
    material_textures.resize(materials.len(), MaterialTextures::default());
    material_textures[no_material_coloured as usize].vertex_colours = true;
    // A file material on a primitive with vertex colours: the importer
    // makes a material of its own, the same but for its base colour, also
    // multiplied by the colours. Here too, one per file material.
    let mut coloured_variant = std::collections::HashMap::<u32, u32>::new();
    let mut colours: Vec<[f32; 3]> = Vec::new();

    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut triangles = Vec::new();
    let mut face_normals = Vec::new();
    let mut tri_material = Vec::new();
    let mut edges = Vec::new();
    let mut solids = super::solids::Solids::default();
    // Edge ids count over the annotated meshes in document order.
    let mut id_base = std::collections::HashMap::new();
    if let Some(stored) = stored {
        let mut next = 1u32;
        for s in stored {
            id_base.insert(s.mesh, next);
            next += s.edges.len() as u32;
        }
    }
    let mut warned_no_material = false;
    for inst in &instances {
        let Some(mesh) = loaded.meshes.iter().find(|m| m.index == inst.mesh) else {
            continue;
        };
        let world = inst.world;
        let normal_matrix = mat3_of(&world).inverse().transpose();
        let mirrored = mat3_of(&world).determinant() < 0.0;
        let first_vertex = positions.len() as u32;
        let first_triangle = triangles.len() as u32;
        positions.extend(mesh.positions.iter().map(|&p| world.transform_point3(p)));
        for &set in &sets_used {
            texcoords[set].resize(positions.len(), [0.0; 2]);
        }
        match &mesh.normals {
            Some(ns) => normals.extend(ns.iter().map(|n| {
                (normal_matrix * n.as_dvec3())
                    .try_normalize()
                    .map(|v| v.as_vec3())
            })),
            None => normals.extend(std::iter::repeat_n(None, mesh.positions.len())),
        }
        for prim in &mesh.primitives {
            let coloured = read_vertex_colours(
                doc,
                mesh.index,
                prim,
                first_vertex,
                positions.len(),
                &mut colours,
            )?;
            let material = match prim.material {
                Some(m) if m < file_materials && coloured => {
                    *coloured_variant.entry(m as u32).or_insert_with(|| {
                        materials.push(materials[m]);
                        material_textures.push(MaterialTextures {
                            vertex_colours: true,
                            ..material_textures[m]
                        });
                        (materials.len() - 1) as u32
                    })
                }
                Some(m) if m < file_materials => m as u32,
                _ => {
                    if !warned_no_material {
                        warnings.push(format!(
                            "meshes[{}].primitives[{}]: no material; shaded as Blender and Cycles shade it: {}",
                            mesh.index,
                            prim.primitive,
                            if coloured {
                                "a default Principled BSDF of the vertex colours, roughness 0.5"
                            } else {
                                "Cycles' default surface, diffuse grey 0.8"
                            }
                        ));
                        warned_no_material = true;
                    }
                    if coloured {
                        no_material_coloured
                    } else {
                        no_material
                    }
                }
            };
            if let Some(textured) = material_textures.get(material as usize) {
                for set in textured.sets() {
                    read_texcoords(
                        doc,
                        mesh.index,
                        prim,
                        set,
                        &mut texcoords[set][(first_vertex + prim.first_vertex) as usize..],
                        &mut warned_no_texcoord,
                        &mut warnings,
                    )?;
                }
            }
            for t in 0..prim.triangle_count {
                let tri = mesh.triangles[(prim.first_triangle + t) as usize];
                let [a, b, c] = tri.map(|i| positions[(first_vertex + i) as usize].as_dvec3());
                let mut n = (b - a).cross(c - a);
                if mirrored {
                    n = -n;
                }
                face_normals.push(n.try_normalize().unwrap_or(DVec3::Z).as_vec3());
                triangles.push(tri.map(|i| first_vertex + i));
                tri_material.push(material);
            }
        }
        // The instance's solids (serial work: welding, joining pieces)
        // while its annotated edges are placed in the world.
        let instance_triangles: Vec<[u32; 3]> = triangles[first_triangle as usize..]
            .iter()
            .map(|t| t.map(|v| v - first_vertex))
            .collect();
        let place_edges = |edges: &mut Vec<WorldEdge>| {
            let Some(s) = stored.and_then(|s| s.iter().find(|s| s.mesh == inst.mesh)) else {
                return;
            };
            let base = id_base[&inst.mesh];
            let wd = world.as_dmat4();
            let scale = mat3_of(&world).determinant().abs().cbrt();
            for (k, e) in s.edges.iter().enumerate() {
                if let Some(we) = world_edge(
                    e,
                    &wd,
                    &normal_matrix,
                    scale,
                    first_triangle,
                    base + k as u32,
                    &tri_material,
                ) {
                    edges.push(we);
                }
            }
        };
        rayon::join(
            || {
                solids.add_instance(
                    &positions[first_vertex as usize..],
                    &instance_triangles,
                    mirrored,
                )
            },
            || place_edges(&mut edges),
        );
    }
    if triangles.is_empty() {
        return Err(Error::Empty {
            file,
            message: "the scene has no triangles to render".into(),
        });
    }

    let (lo, hi) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p.as_dvec3()), hi.max(p.as_dvec3())),
    );
    let extent = (hi - lo).length().max(1e-9);
    let camera = pick_camera(loaded, &nodes, choice, width, height, lo, hi)?;
    let mut lights = lights(loaded, &nodes);
    let default_lights = lights.is_empty();
    if default_lights {
        let centre = (lo + hi) / 2.0;
        let to_eye = camera.eye - centre;
        let dir = to_eye.try_normalize().unwrap_or(camera.back);
        let distance = to_eye.length().max(extent);
        lights =
            crate::parts::scene::paper_lights(centre.as_vec3(), dir.as_vec3(), distance as f32)
                .into_iter()
                .filter_map(|l| match l {
                    crate::parts::scene::Light::Point { position, candela } => Some(Light::Point {
                        position: position.as_dvec3(),
                        intensity: [candela as f64 / LM_PER_W; 3],
                    }),
                    _ => None,
                })
                .collect();
    }
    edges.par_iter_mut().for_each(|e| {
        let th = e.phi[1] - e.phi[0];
        let nb = th.cos() * e.u + th.sin() * e.w;
        for (k, p) in [e.p0, e.p1].into_iter().enumerate() {
            for (side, face_normal) in [(0, e.u), (1, nb)] {
                let tri = triangles[e.faces[side] as usize];
                e.shading[k][side] = corner_normal(&positions, &normals, tri, p, face_normal);
            }
        }
    });
    if !colours.is_empty() {
        colours.resize(positions.len(), [1.0; 3]);
    }
    let mut scene = Scene {
        positions,
        normals,
        triangles,
        face_normals,
        tri_material,
        materials,
        material_textures,
        textures,
        texcoords,
        colours,
        lights,
        camera,
        edges,
        solids,
        extent,
        warnings,
        default_lights,
    };
    scene.give_edges_their_textures();
    Ok(scene)
}

/// Read a primitive's COLOR_0, if it has one, into `colours` (grown to
/// `vertices`, white where unset), as Cycles reads them back from Blender
/// ([`vertex_colour_as_stored`]); returns whether it had one.
fn read_vertex_colours(
    doc: &Document,
    mesh: usize,
    prim: &PrimitiveRange,
    first_vertex: u32,
    vertices: usize,
    colours: &mut Vec<[f32; 3]>,
) -> Result<bool> {
    let Some(value) = doc.json.pointer(&format!(
        "/meshes/{mesh}/primitives/{}/attributes/COLOR_0",
        prim.primitive
    )) else {
        return Ok(false);
    };
    let path = format!(
        "meshes[{mesh}].primitives[{}].attributes.COLOR_0",
        prim.primitive
    );
    let index = value
        .as_u64()
        .ok_or_else(|| doc.invalid(&path, format!("{value} is not an accessor index")))?;
    let read = crate::load::accessor::read_colours(doc, index as usize, &path)?;
    if read.len() != prim.vertex_count as usize {
        return Err(doc.invalid(
            &path,
            format!(
                "{} colours for the primitive's {} vertices",
                read.len(),
                prim.vertex_count
            ),
        ));
    }
    colours.resize(vertices, [1.0; 3]);
    let start = (first_vertex + prim.first_vertex) as usize;
    for (slot, c) in colours[start..].iter_mut().zip(read) {
        *slot = c.map(|x| vertex_colour_as_stored(x as f64) as f32);
    }
    Ok(true)
}

/// Read TEXCOORD_`set` of a primitive into `out` (its vertices' slots);
/// a primitive without it keeps zeros, as Cycles reads a missing UV map,
/// with one warning.
fn read_texcoords(
    doc: &Document,
    mesh: usize,
    prim: &PrimitiveRange,
    set: usize,
    out: &mut [[f32; 2]],
    warned: &mut bool,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let path = format!(
        "meshes[{mesh}].primitives[{}].attributes.TEXCOORD_{set}",
        prim.primitive
    );
    let Some(index) = doc
        .json
        .pointer(&format!(
            "/meshes/{mesh}/primitives/{}/attributes/TEXCOORD_{set}",
            prim.primitive
        ))
        .and_then(Value::as_u64)
    else {
        if !*warned {
            warnings.push(format!(
                "{path}: missing, but its material's texture reads it; texture coordinates (0, 0) used"
            ));
            *warned = true;
        }
        return Ok(());
    };
    let decoded = crate::load::accessor::read_floats(doc, index as usize, &path, 2)?;
    if decoded.count != prim.vertex_count as usize {
        return Err(doc.invalid(
            &path,
            format!(
                "has {} elements but POSITION has {}",
                decoded.count, prim.vertex_count
            ),
        ));
    }
    for (slot, uv) in out.iter_mut().zip(decoded.values.chunks_exact(2)) {
        *slot = [uv[0], uv[1]];
    }
    Ok(())
}

/// Texture `r`'s coordinates at barycentric (u, v) of the triangle with
/// vertices `corners` (weights 1 − u − v, u, v), from the per-vertex
/// `uvs` of its set, its KHR_texture_transform applied.
fn texcoord_at(r: &TextureRef, uvs: &[[f32; 2]], corners: [u32; 3], u: f64, v: f64) -> [f64; 2] {
    let [a, b, c] = corners.map(|i| uvs[i as usize]);
    let at = |k: usize| (1.0 - u - v) * a[k] as f64 + u * b[k] as f64 + v * c[k] as f64;
    let uv = [at(0), at(1)];
    r.transform.map_or(uv, |t| t.apply(uv))
}

/// Barycentric weights (u, v) of `p` for corners b and c of triangle abc
/// (a's weight 1 − u − v), of p's projection onto its plane.
fn barycentric(a: DVec3, b: DVec3, c: DVec3, p: DVec3) -> (f64, f64) {
    let (e1, e2, d) = (b - a, c - a, p - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det.abs() <= 1e-300 {
        return (1.0 / 3.0, 1.0 / 3.0);
    }
    let u = (d22 * d1 - d12 * d2) / det;
    let v = (d11 * d2 - d12 * d1) / det;
    (u, v)
}

fn world_edge(
    e: &AnnotatedEdge,
    world: &DMat4,
    normal_matrix: &DMat3,
    scale: f64,
    first_triangle: u32,
    id: u32,
    tri_material: &[u32],
) -> Option<WorldEdge> {
    let p0 = world.transform_point3(e.p0.as_dvec3());
    let p1 = world.transform_point3(e.p1.as_dvec3());
    let u = (*normal_matrix * e.normal_a.as_dvec3()).try_normalize()?;
    let nb = (*normal_matrix * e.normal_b.as_dvec3()).try_normalize()?;
    let w = (nb - nb.dot(u) * u).try_normalize()?;
    let faces = e.faces.map(|f| first_triangle + f);
    let material = *tri_material.get(faces[0] as usize)?;
    Some(WorldEdge {
        id,
        p0,
        p1,
        u,
        w,
        phi: [e.phi[0] as f64, e.phi[1] as f64],
        radius: e.radius as f64 * scale,
        concave: e.flags & crate::annotate::flags::CONCAVE != 0,
        faces,
        material,
        textured_material: None,
        shading: [[u, nb], [u, nb]],
    })
}

/// The vertex normal of triangle `tri` at its corner nearest `p`, turned
/// to agree with `face_normal`; `face_normal` itself without normals.
fn corner_normal(
    positions: &[Vec3],
    normals: &[Option<Vec3>],
    triangle: [u32; 3],
    p: DVec3,
    face_normal: DVec3,
) -> DVec3 {
    let nearest = triangle
        .iter()
        .min_by(|&&a, &&b| {
            let da = (positions[a as usize].as_dvec3() - p).length_squared();
            let db = (positions[b as usize].as_dvec3() - p).length_squared();
            da.total_cmp(&db)
        })
        .copied()
        .unwrap_or(triangle[0]);
    match normals[nearest as usize] {
        Some(n) => {
            let n = n.as_dvec3();
            if n.dot(face_normal) < 0.0 {
                -n
            } else {
                n
            }
        }
        None => face_normal,
    }
}

fn pick_camera(
    loaded: &Loaded,
    nodes: &[(usize, Mat4)],
    choice: &CameraChoice,
    width: usize,
    height: usize,
    lo: DVec3,
    hi: DVec3,
) -> Result<Camera> {
    let doc = &loaded.document;
    let cams = camera_nodes(loaded, nodes);
    let list = || {
        cams.iter()
            .enumerate()
            .map(|(i, &(n, c, _))| {
                let name = doc.root.nodes[n]
                    .name
                    .clone()
                    .or_else(|| doc.root.cameras[c].name.clone())
                    .unwrap_or_else(|| format!("nodes[{n}]"));
                format!("{i}: {name}")
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let chosen = match choice {
        CameraChoice::First => cams.first().copied(),
        CameraChoice::Index(i) => Some(*cams.get(*i).ok_or_else(|| {
            Error::Options(format!(
                "--camera {i}: {} has {} camera(s) in its scene{}",
                doc.file.display(),
                cams.len(),
                if cams.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", list())
                }
            ))
        })?),
        CameraChoice::Name(name) => Some(
            *cams
                .iter()
                .find(|&&(n, c, _)| {
                    doc.root.nodes[n].name.as_deref() == Some(name)
                        || doc.root.cameras[c].name.as_deref() == Some(name)
                })
                .ok_or_else(|| {
                    Error::Options(format!(
                        "--camera {name}: no camera of that name in {} (cameras: {})",
                        doc.file.display(),
                        if cams.is_empty() {
                            "none".to_string()
                        } else {
                            list()
                        }
                    ))
                })?,
        ),
    };
    let Some((n, c, world)) = chosen else {
        return Ok(Camera::default_view(lo, hi, width, height));
    };
    let cam = &doc.root.cameras[c];
    let w = world.as_dmat4();
    let eye = w.transform_point3(DVec3::ZERO);
    let right = w.transform_vector3(DVec3::X).normalize();
    let up0 = w.transform_vector3(DVec3::Y);
    let back0 = w.transform_vector3(DVec3::Z);
    // Orthonormalise (a node may carry scale or shear).
    let back = back0.normalize();
    let right = (right - right.dot(back) * back).normalize();
    let up = back.cross(right);
    let _ = up0;
    let path = format!("cameras[{c}]");
    let json = doc
        .json
        .pointer(&format!("/cameras/{c}"))
        .cloned()
        .unwrap_or(Value::Null);
    let (projection, znear) = match json.get("type").and_then(Value::as_str) {
        Some("orthographic") => {
            let o = json.get("orthographic");
            let ymag = o
                .and_then(|o| o.get("ymag"))
                .and_then(Value::as_f64)
                .unwrap_or(1.0);
            let znear = o
                .and_then(|o| o.get("znear"))
                .and_then(Value::as_f64)
                .unwrap_or(0.0);
            if ymag.is_nan() || ymag <= 0.0 {
                return Err(doc.invalid(
                    &path,
                    format!("orthographic ymag must be positive, is {ymag}"),
                ));
            }
            (Projection::Orthographic { ymag }, znear)
        }
        _ => {
            let p = json.get("perspective");
            let yfov = p
                .and_then(|p| p.get("yfov"))
                .and_then(Value::as_f64)
                .unwrap_or(DEFAULT_YFOV);
            let znear = p
                .and_then(|p| p.get("znear"))
                .and_then(Value::as_f64)
                .unwrap_or(1e-3);
            if !(yfov > 0.0 && yfov < std::f64::consts::PI) {
                return Err(doc.invalid(&path, format!("yfov must be in (0, π), is {yfov}")));
            }
            (Projection::Perspective { yfov }, znear.max(1e-9))
        }
    };
    let name = doc.root.nodes[n]
        .name
        .clone()
        .or_else(|| cam.name.clone())
        .unwrap_or_else(|| format!("nodes[{n}]"));
    Ok(Camera {
        name,
        eye,
        right,
        up,
        back,
        projection,
        znear,
        width,
        height,
        pixel_scale: Camera::scale_of(projection, height),
    })
}
