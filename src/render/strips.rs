//! The face strips that the fillets replace, per triangle, for the face
//! pass: which of its samples the bevel cuts away.
//!
//! A fillet of radius r on an edge turning by θ meets its two faces along
//! tangent lines r·tan(θ/2) from the sharp edge (its axis lies r/cos(θ/2)
//! from the edge on the bisector, and the tangent points' feet r·tan(θ/2)
//! along each face, as `splat::draw_edge` draws them); the strip
//! of each face between the edge and its tangent line is not there on the
//! bevelled part. The composite takes the edge pass's exact area of those
//! strips in each pixel (`EdgeBuffers::cut`) and, from the face samples
//! that land in them, how bright the faces were there
//! ([`super::face::FaceBuffers::strip_radiance`]): the faces keep their
//! light less the strips' area times that radiance. Where a glint or a
//! shadow's edge runs along the fillet, the strips are not as bright as
//! the rest of the pixel's faces, and taking the pixel's mean for them
//! instead (`face × (1 − A)`) puts the glint's light in the wrong place.

use glam::DVec3;
use rayon::prelude::*;

use super::scene::{Scene, WorldEdge};

/// One face strip: the points q of its face's plane with
/// 0 ≤ (q − origin)·along ≤ length and 0 ≤ (q − origin)·into < width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strip {
    pub origin: DVec3,
    /// Unit direction of the edge, P0 → P1.
    pub along: DVec3,
    pub length: f64,
    /// Unit direction in the face's plane, across the edge into the face.
    pub into: DVec3,
    /// The tangent offset r·tan(θ/2).
    pub width: f64,
}

impl Strip {
    /// Whether `point` (on the strip's face) lies in the strip.
    #[inline]
    pub fn contains(&self, point: DVec3) -> bool {
        let d = point - self.origin;
        let (s, a) = (d.dot(self.along), d.dot(self.into));
        (0.0..=self.length).contains(&s) && (0.0..self.width).contains(&a)
    }
}

/// The two face strips of a fillet, on faces A and B: each with its face's
/// normal and its direction into that face, as the edge pass draws their
/// cut (`splat::draw_edge`). Turning by θ = φ1 − φ0 from nA = N(φ0) to
/// nB = N(φ1), a convex edge's faces lie behind the turn (−W from face A,
/// and the component of nA along face B, turned back, from face B); a
/// concave edge's ahead of it.
pub fn face_strips(e: &WorldEdge) -> [(DVec3, DVec3); 2] {
    let sign = if e.concave { -1.0 } else { 1.0 };
    let (sin, cos) = crate::edge_pass::trig::sin_cos(e.phi[1]);
    let nb = cos * e.u + sin * e.w;
    let into_a = sign * -e.w;
    let into_b = sign * -((e.u - e.u.dot(nb) * nb).normalize_or_zero());
    [(e.u, into_a), (nb, into_b)]
}

/// Per triangle, the strips that may overlap it (CSR: the strips of
/// triangle t are `strips[index[first[t]..first[t + 1]]]`).
#[derive(Debug, Default)]
pub struct FaceStrips {
    first: Vec<u32>,
    index: Vec<u32>,
    strips: Vec<Strip>,
}

impl FaceStrips {
    /// No strips at all.
    pub const EMPTY: FaceStrips = FaceStrips {
        first: Vec::new(),
        index: Vec::new(),
        strips: Vec::new(),
    };

    /// The strips of `scene`'s annotated edges whose face is on screen
    /// (`on_screen`, per triangle: the others are never sampled), each
    /// given to the triangles of its face that it overlaps: from the
    /// face's triangle at the edge, across triangles that share a vertex
    /// with one already given it, lie in the face's plane, and meet the
    /// strip's rectangle (by their extent along and across it). A strip
    /// wider than the triangles beside it (a fillet of many pixels on a
    /// finely tessellated face) so reaches every triangle it covers. A
    /// face whose triangles do not share vertices (split at a seam of its
    /// vertex data) is followed only up to the seam; past it the
    /// composite takes the pixel's mean for the strip, as it does where
    /// no sample lands in one.
    pub fn build(scene: &Scene, on_screen: &[bool]) -> FaceStrips {
        let n_tris = scene.triangles.len();
        let n_verts = scene.positions.len();
        let candidates: Vec<(usize, usize)> = scene
            .edges
            .iter()
            .enumerate()
            .flat_map(|(k, e)| {
                (0..2).map(move |side| (k, side)).filter(move |&(_, side)| {
                    on_screen
                        .get(e.faces[side] as usize)
                        .copied()
                        .unwrap_or(false)
                })
            })
            .collect();
        if candidates.is_empty() {
            return FaceStrips {
                first: vec![0; n_tris + 1],
                ..FaceStrips::EMPTY
            };
        }
        // Triangles by vertex (CSR).
        let mut vfirst = vec![0u32; n_verts + 1];
        for tri in &scene.triangles {
            for &v in tri {
                vfirst[v as usize + 1] += 1;
            }
        }
        for v in 0..n_verts {
            vfirst[v + 1] += vfirst[v];
        }
        let mut vtris = vec![0u32; vfirst[n_verts] as usize];
        let mut fill = vfirst.clone();
        for (t, tri) in scene.triangles.iter().enumerate() {
            for &v in tri {
                vtris[fill[v as usize] as usize] = t as u32;
                fill[v as usize] += 1;
            }
        }
        let at_vertex =
            |v: u32| &vtris[vfirst[v as usize] as usize..vfirst[v as usize + 1] as usize];
        let slack = 1e-9 * scene.extent;
        // Each candidate's strip and the triangles it reaches, in chunks
        // (one scratch list each), joined in order.
        // Per chunk: its strips, and (strip in the chunk, triangle) pairs.
        type Chunk = (Vec<Strip>, Vec<(u32, u32)>);
        let chunks: Vec<Chunk> = candidates
            .par_chunks(4096)
            .map(|chunk| {
                let (mut strips, mut pairs) = (Vec::new(), Vec::new());
                let mut given: Vec<u32> = Vec::new();
                for &(k, side) in chunk {
                    let e = &scene.edges[k];
                    let axis = e.p1 - e.p0;
                    let length = axis.length();
                    let half = 0.5 * (e.phi[1] - e.phi[0]);
                    let width = e.radius * half.tan();
                    if length <= 0.0 || !(width > 0.0 && width.is_finite()) {
                        continue;
                    }
                    let (normal, into) = face_strips(e)[side];
                    if into == DVec3::ZERO {
                        continue;
                    }
                    let along = axis / length;
                    let strip = Strip {
                        origin: e.p0,
                        along,
                        length,
                        into,
                        width,
                    };
                    let overlaps = |t: u32| {
                        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                        for &v in &scene.triangles[t as usize] {
                            let d = scene.positions[v as usize].as_dvec3() - strip.origin;
                            let c = [d.dot(along), d.dot(into)];
                            for i in 0..2 {
                                lo[i] = lo[i].min(c[i]);
                                hi[i] = hi[i].max(c[i]);
                            }
                        }
                        lo[0] <= length + slack
                            && hi[0] >= -slack
                            && lo[1] < width
                            && hi[1] >= -slack
                    };
                    // Breadth first over the triangles given the strip; one
                    // met again is tested again (cheaply), so that only those
                    // given it need remembering.
                    given.clear();
                    given.push(e.faces[side]);
                    let mut next = 0;
                    while next < given.len() {
                        let t = given[next];
                        next += 1;
                        for &v in &scene.triangles[t as usize] {
                            for &n in at_vertex(v) {
                                if !given.contains(&n)
                                    && scene.in_plane(n, normal, e.p0)
                                    && overlaps(n)
                                {
                                    given.push(n);
                                }
                            }
                        }
                    }
                    for &t in &given {
                        pairs.push((strips.len() as u32, t));
                    }
                    strips.push(strip);
                }
                (strips, pairs)
            })
            .collect();
        let mut first = vec![0u32; n_tris + 1];
        for (_, pairs) in &chunks {
            for &(_, t) in pairs {
                first[t as usize + 1] += 1;
            }
        }
        for t in 0..n_tris {
            first[t + 1] += first[t];
        }
        let mut index = vec![0u32; first[n_tris] as usize];
        let mut fill = first.clone();
        let mut strips = Vec::new();
        for (chunk_strips, pairs) in chunks {
            let base = strips.len() as u32;
            for (s, t) in pairs {
                index[fill[t as usize] as usize] = base + s;
                fill[t as usize] += 1;
            }
            strips.extend(chunk_strips);
        }
        FaceStrips {
            first,
            index,
            strips,
        }
    }

    /// Whether `point`, on triangle `tri`, lies in a strip that a fillet
    /// replaces.
    #[inline]
    pub fn cut_away(&self, tri: u32, point: DVec3) -> bool {
        let t = tri as usize;
        match (self.first.get(t), self.first.get(t + 1)) {
            (Some(&a), Some(&b)) => self.index[a as usize..b as usize]
                .iter()
                .any(|&s| self.strips[s as usize].contains(point)),
            _ => false,
        }
    }

    /// Number of strips.
    pub fn len(&self) -> usize {
        self.strips.len()
    }

    /// Whether no triangle has a strip.
    pub fn is_empty(&self) -> bool {
        self.strips.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::face::tests::scene_of;

    /// The triangle of `scene` in the plane of `normal` through `origin`
    /// that holds `q` (barycentric coordinates ≥ −1e-9), if any.
    fn triangle_holding(scene: &Scene, normal: DVec3, origin: DVec3, q: DVec3) -> Option<u32> {
        (0..scene.triangles.len() as u32).find(|&t| {
            if !scene.in_plane(t, normal, origin) {
                return false;
            }
            let [a, b, c] =
                scene.triangles[t as usize].map(|v| scene.positions[v as usize].as_dvec3());
            let n = (b - a).cross(c - a);
            let area = n.length_squared();
            let u = (q - a).cross(c - a).dot(n) / area;
            let v = (b - a).cross(q - a).dot(n) / area;
            u >= -1e-9 && v >= -1e-9 && u + v <= 1.0 + 1e-9
        })
    }

    /// On every fixture part with its default annotation, each feature
    /// edge's two strips hold the points of their faces within the tangent
    /// offset r·tan(θ/2) of the edge, and not those past it: at the middle
    /// of the edge and half a strip's width from either end (where the
    /// point may lie in another triangle of the face than the one at the
    /// edge, which the walk across the face must reach). A strip turned
    /// the wrong way would put its points off the face, where no triangle
    /// holds them.
    #[test]
    fn strips_hold_the_face_points_within_the_tangent_offset() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for name in [
            "fixtures/comparison/cube_four_lights.glb",
            "fixtures/comparison/l_bracket_sun.glb",
            "fixtures/parts/hex_nut.glb",
        ] {
            let (scene, _, _) = scene_of(&root.join(name), 64, 48, true);
            let strips = FaceStrips::build(&scene, &vec![true; scene.triangles.len()]);
            assert!(!scene.edges.is_empty(), "{name}: no feature edges");
            let (mut inside, mut outside) = (0, 0);
            for (k, e) in scene.edges.iter().enumerate() {
                let axis = e.p1 - e.p0;
                let (len, dir) = (axis.length(), axis.normalize());
                let w = e.radius * (0.5 * (e.phi[1] - e.phi[0])).tan();
                for (side, (normal, into)) in face_strips(e).into_iter().enumerate() {
                    // `into` lies in the face's plane, across the edge (to
                    // 1e-5: the annotation's normals and the positions are
                    // float32, and a hex nut's faces are not axis-aligned).
                    assert!(
                        into.dot(normal).abs() < 1e-5 && into.dot(dir).abs() < 1e-5,
                        "{name} edge {k}"
                    );
                    for s in [0.5 * w, 0.5 * len, len - 0.5 * w] {
                        for (f, expect) in [(0.25, true), (0.75, true), (1.5, false)] {
                            let q = e.p0 + dir * s + into * (f * w);
                            let Some(t) = triangle_holding(&scene, normal, e.p0, q) else {
                                assert!(!expect, "{name} edge {k} side {side}: the strip's point at {f} w is on no triangle of its face");
                                continue;
                            };
                            if expect {
                                assert!(strips.cut_away(t, q), "{name} edge {k} side {side}: {s} along, {f} w across, triangle {t}");
                                inside += 1;
                            } else if !strips.cut_away(t, q) {
                                outside += 1;
                            } else {
                                // Past this strip, a point may still lie
                                // in another edge's (near a corner).
                                let near_other = scene.edges.iter().enumerate().any(|(j, o)| {
                                    j != k && {
                                        let d = (o.p1 - o.p0).normalize();
                                        let r = q - o.p0;
                                        (r - d * r.dot(d)).length()
                                            < 2.0 * o.radius * (0.5 * (o.phi[1] - o.phi[0])).tan()
                                    }
                                });
                                assert!(
                                    near_other,
                                    "{name} edge {k} side {side}: {f} w across is cut away"
                                );
                            }
                        }
                    }
                }
            }
            assert!(
                inside > 0 && outside > 0,
                "{name}: {inside} inside, {outside} outside"
            );
        }
    }
}
