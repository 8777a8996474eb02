//! Closed solids, and the back faces of them that no ray from the camera
//! can reach first: the face pass leaves those out of its raster.
//!
//! A mesh instance's triangles, welded where their positions are identical,
//! fall into connected pieces. A piece in which every edge joins exactly
//! two triangles that traverse it in opposite directions is the oriented
//! boundary of a solid; its signed volume ∑ a·(b × c)/6 tells whether the
//! wound normals point out of it (positive) or into it.
//!
//! Seen from a point outside the solid, a ray that meets one of its
//! triangles whose outward normal faces away from the ray's origin (a back
//! face) leaves the solid there, so it has entered it before, through
//! another of its triangles nearer along the ray: the back face is hidden.
//! (Along the ray up to the first surface met, the winding number stays
//! that of the origin, 0; at a back face the side it comes from has
//! winding 1.) Every camera ray starts outside a solid all of whose
//! vertices lie beyond the near plane: the solid then lies wholly beyond
//! it, and rays start on the near plane (an orthographic camera) or at the
//! eye in front of it. Such a solid's back faces need not be rasterised;
//! every pixel and sample comes out as it would with them (they never win
//! a sample nor show in a pixel's exact coverage), only sooner. Pieces
//! that are open, non-manifold, inconsistently wound or of no volume, or
//! that the near plane cuts, are drawn whole: surfaces stay double-sided.
//! The argument assumes the surface does not pass through itself, as the
//! boundary of a real part does not.

use glam::{DVec3, Vec3};

use super::scene::Camera;
use crate::weld::weld;

/// "Not part of a closed solid".
const NONE: u32 = u32::MAX;

/// The closed solids of a scene, found per mesh instance.
#[derive(Clone, Debug, Default)]
pub struct Solids {
    /// Per scene triangle: its solid, or NONE.
    solid_of: Vec<u32>,
    /// Per solid: +1 when the triangles' (mirror-corrected) normals point
    /// out of it, −1 when into it.
    outward: Vec<f64>,
    /// Per solid: the bounding box of its vertices.
    bounds: Vec<(DVec3, DVec3)>,
}

/// Union–find over triangles with path halving.
fn root(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let up = parent[parent[i as usize] as usize];
        parent[i as usize] = up;
        i = up;
    }
    i
}

impl Solids {
    /// Number of solids found.
    pub fn count(&self) -> usize {
        self.outward.len()
    }

    /// Add one mesh instance's triangles: `triangles` index `positions`
    /// (the instance's own world-space vertices), and the scene numbers
    /// them from `self`'s current count on. `mirrored` instances have
    /// their winding reversed (their normals are turned back to match).
    pub fn add_instance(&mut self, positions: &[Vec3], triangles: &[[u32; 3]], mirrored: bool) {
        let first = self.solid_of.len();
        self.solid_of.resize(first + triangles.len(), NONE);
        let remap = weld(positions, 0.0).remap;
        // Welded corners in the order of the corrected winding; a triangle
        // that welding collapses has no area and no sides, and is left out.
        let corners: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| remap[v as usize]);
                if mirrored {
                    [a, c, b]
                } else {
                    [a, b, c]
                }
            })
            .collect();
        let kept = |t: usize| {
            let [a, b, c] = corners[t];
            a != b && b != c && c != a
        };
        let vertices = remap.iter().map(|&v| v as usize + 1).max().unwrap_or(0);
        let (start, half) = crate::edges::half_edges_by_edge(vertices, &corners, kept);
        let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut open = vec![false; triangles.len()];
        for v in 0..vertices {
            let bucket = &half[start[v] as usize..start[v + 1] as usize];
            // Each run of one higher vertex is one undirected edge: closed
            // and consistently wound when it is exactly two half-edges, one
            // each way (the one that starts at the lower vertex v, and the
            // other).
            for run in bucket.chunk_by(|x, y| x.0 == y.0) {
                let from_lower =
                    |h: &(u32, u32)| corners[h.1 as usize / 3][h.1 as usize % 3] == v as u32;
                if run.len() == 2 && from_lower(&run[0]) != from_lower(&run[1]) {
                    let (ta, tb) = (run[0].1 / 3, run[1].1 / 3);
                    let (ra, rb) = (root(&mut parent, ta), root(&mut parent, tb));
                    parent[ra.max(rb) as usize] = ra.min(rb);
                } else {
                    for h in run {
                        open[h.1 as usize / 3] = true;
                    }
                }
            }
        }
        // Per piece: open or not, signed volume (about its first vertex,
        // which keeps the sum's rounding to the piece's own size) and box.
        struct Piece {
            open: bool,
            origin: DVec3,
            volume: f64,
            lo: DVec3,
            hi: DVec3,
        }
        let mut piece_of = vec![NONE; triangles.len()];
        let mut pieces: Vec<Piece> = Vec::new();
        for t in 0..triangles.len() {
            if !kept(t) {
                continue;
            }
            let r = root(&mut parent, t as u32) as usize;
            let [a, b, c] = corrected(positions, &triangles[t], mirrored);
            if piece_of[r] == NONE {
                piece_of[r] = pieces.len() as u32;
                pieces.push(Piece {
                    open: false,
                    origin: a,
                    volume: 0.0,
                    lo: a,
                    hi: a,
                });
            }
            let piece = &mut pieces[piece_of[r] as usize];
            piece.open |= open[t];
            let o = piece.origin;
            piece.volume += (a - o).dot((b - o).cross(c - o)) / 6.0;
            for q in [a, b, c] {
                piece.lo = piece.lo.min(q);
                piece.hi = piece.hi.max(q);
            }
        }
        // A piece's triangles are closed only when none of them is open.
        let mut solid_of_piece = vec![NONE; pieces.len()];
        for (k, piece) in pieces.iter().enumerate() {
            let size = (piece.hi - piece.lo).max_element();
            if piece.open || piece.volume.abs() <= 1e-9 * size * size * size {
                continue;
            }
            solid_of_piece[k] = self.outward.len() as u32;
            self.outward.push(piece.volume.signum());
            self.bounds.push((piece.lo, piece.hi));
        }
        for t in 0..triangles.len() {
            if kept(t) {
                let r = root(&mut parent, t as u32) as usize;
                self.solid_of[first + t] = solid_of_piece[piece_of[r] as usize];
            }
        }
    }

    /// +1 when scene triangle `t`'s (mirror-corrected) normal points out
    /// of the closed solid it bounds, −1 when into it; `None` when it
    /// bounds no closed solid (a sheet, seen from either side).
    pub fn outward_of(&self, t: usize) -> Option<f64> {
        match self.solid_of.get(t) {
            Some(&s) if s != NONE => Some(self.outward[s as usize]),
            _ => None,
        }
    }

    /// Per scene triangle: whether it is a back face of a closed solid
    /// that lies wholly beyond `camera`'s near plane, facing away from the
    /// camera by more than 1e-6 in cosine (a triangle seen edge-on is kept,
    /// whatever its rounding), so hidden by the solid's own front.
    pub fn hidden_back_faces(
        &self,
        camera: &Camera,
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        face_normals: &[Vec3],
    ) -> Vec<bool> {
        let beyond_near: Vec<bool> = self
            .bounds
            .iter()
            .map(|&(lo, hi)| {
                box_corners(lo, hi)
                    .iter()
                    .all(|&corner| camera.to_camera(corner).z > camera.znear)
            })
            .collect();
        use rayon::prelude::*;
        (0..triangles.len())
            .into_par_iter()
            .map(|t| {
                let s = self.solid_of.get(t).copied().unwrap_or(NONE);
                if s == NONE || !beyond_near[s as usize] {
                    return false;
                }
                let corner = positions[triangles[t][0] as usize].as_dvec3();
                let facing = face_normals[t]
                    .as_dvec3()
                    .dot(camera.view_direction(corner));
                self.outward[s as usize] * facing < -1e-6
            })
            .collect()
    }
}

/// The corners of `t` in world space, in the order of its corrected
/// winding (reversed for a mirrored instance).
fn corrected(positions: &[Vec3], t: &[u32; 3], mirrored: bool) -> [DVec3; 3] {
    let [a, b, c] = t.map(|v| positions[v as usize].as_dvec3());
    if mirrored {
        [a, c, b]
    } else {
        [a, b, c]
    }
}

/// The eight corners of the box [lo, hi].
pub(crate) fn box_corners(lo: DVec3, hi: DVec3) -> [DVec3; 8] {
    std::array::from_fn(|k| {
        DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube as CAD exports it: each face its own four vertices,
    /// wound outwards (counter-clockwise seen from outside).
    fn split_cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        // Per face: its normal axis and sign; corners counter-clockwise
        // about the outward normal.
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = positions.len() as u32;
                for (a, b) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                    let mut p = [0.0f32; 3];
                    p[axis] = if sign > 0.0 { 1.0 } else { 0.0 };
                    // u × v = axis, so (u, v) order is counter-clockwise
                    // about +axis; reversed about −axis.
                    if sign > 0.0 {
                        (p[u], p[v]) = (a, b);
                    } else {
                        (p[u], p[v]) = (b, a);
                    }
                    positions.push(Vec3::from_array(p));
                }
                triangles.push([base, base + 1, base + 2]);
                triangles.push([base, base + 2, base + 3]);
            }
        }
        (positions, triangles)
    }

    /// Wound normals, reversed for a mirrored instance, as the scene keeps
    /// them.
    fn normals(p: &[Vec3], t: &[[u32; 3]], mirrored: bool) -> Vec<Vec3> {
        t.iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| p[v as usize]);
                let n = (b - a).cross(c - a).normalize();
                if mirrored {
                    -n
                } else {
                    n
                }
            })
            .collect()
    }

    fn camera() -> Camera {
        Camera::default_view(DVec3::ZERO, DVec3::ONE, 64, 48)
    }

    /// The triangles of the cube facing away from the default view's eye
    /// (which looks from +x, +y, +z): the three faces at 0.
    fn back_of_cube(p: &[Vec3], t: &[[u32; 3]]) -> Vec<bool> {
        let eye = camera().eye;
        t.iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| p[v as usize].as_dvec3());
                (b - a).cross(c - a).dot(eye - a) < 0.0
            })
            .collect()
    }

    fn hidden(
        solids: &Solids,
        p: &[Vec3],
        t: &[[u32; 3]],
        mirrored: bool,
        cam: &Camera,
    ) -> Vec<bool> {
        solids.hidden_back_faces(cam, p, t, &normals(p, t, mirrored))
    }

    #[test]
    fn a_split_cube_is_one_solid_whose_back_faces_are_hidden() {
        let (p, t) = split_cube();
        let mut solids = Solids::default();
        solids.add_instance(&p, &t, false);
        assert_eq!(solids.count(), 1);
        assert_eq!(solids.outward, vec![1.0]);
        let h = hidden(&solids, &p, &t, false, &camera());
        assert_eq!(h, back_of_cube(&p, &t));
        assert_eq!(h.iter().filter(|&&x| x).count(), 6);
    }

    /// Wound inwards, the cube is still a solid; the triangles hidden are
    /// the same ones by position (their wound normals now face the eye).
    #[test]
    fn an_inside_out_cube_hides_the_same_triangles() {
        let (p, mut t) = split_cube();
        let back = back_of_cube(&p, &t);
        for tri in &mut t {
            tri.swap(1, 2);
        }
        let mut solids = Solids::default();
        solids.add_instance(&p, &t, false);
        assert_eq!(solids.outward, vec![-1.0]);
        assert_eq!(hidden(&solids, &p, &t, false, &camera()), back);
    }

    /// A mirrored instance (x → −x, winding reversed by the mirror, the
    /// scene's normals turned back): one outward solid, and what it hides
    /// faces away from the eye.
    #[test]
    fn a_mirrored_cube_hides_its_back_faces() {
        let (mut p, t) = split_cube();
        for q in &mut p {
            q.x = 1.0 - q.x; // a mirror, kept in the unit box
        }
        let mut solids = Solids::default();
        solids.add_instance(&p, &t, true);
        assert_eq!(solids.outward, vec![1.0]);
        let h = hidden(&solids, &p, &t, true, &camera());
        let eye = camera().eye;
        let n = normals(&p, &t, true);
        for (k, tri) in t.iter().enumerate() {
            let a = p[tri[0] as usize].as_dvec3();
            assert_eq!(h[k], n[k].as_dvec3().dot(eye - a) < 0.0, "triangle {k}");
        }
        assert_eq!(h.iter().filter(|&&x| x).count(), 6);
    }

    /// Open, inconsistently wound, non-manifold and flat pieces are no
    /// solids: nothing of them is hidden.
    #[test]
    fn pieces_that_bound_no_solid_hide_nothing() {
        let (p, t) = split_cube();
        let open: Vec<[u32; 3]> = t[1..].to_vec();
        let mut flipped = t.clone();
        flipped[3].swap(1, 2);
        let mut doubled = t.clone();
        doubled.push(t[0]);
        // Two triangles back to back: closed and consistent, of no volume.
        let sheet = vec![[0, 1, 2], [0, 2, 1]];
        for (name, tris) in [
            ("open", open),
            ("flipped", flipped),
            ("non-manifold", doubled),
            ("sheet", sheet),
        ] {
            let mut solids = Solids::default();
            solids.add_instance(&p, &tris, false);
            assert_eq!(solids.count(), 0, "{name}");
            let h = hidden(&solids, &p, &tris, false, &camera());
            assert!(h.iter().all(|&x| !x), "{name}");
        }
    }

    /// From inside the cube, or with the near plane through it, its back
    /// faces are seen: nothing is hidden.
    #[test]
    fn nothing_is_hidden_from_inside_or_past_the_near_plane() {
        let (p, t) = split_cube();
        let mut solids = Solids::default();
        solids.add_instance(&p, &t, false);
        let mut inside = camera();
        inside.eye = DVec3::splat(0.5);
        let mut cut = camera();
        cut.znear = (DVec3::splat(0.5) - cut.eye).dot(-cut.back);
        for cam in [inside, cut] {
            assert!(hidden(&solids, &p, &t, false, &cam).iter().all(|&x| !x));
        }
    }

    /// Two instances of the cube, the second far off: each is its own
    /// solid, numbered in turn, and a collapsed triangle (two corners
    /// welded) leaves its cube closed.
    #[test]
    fn instances_are_solids_of_their_own() {
        let (p, t) = split_cube();
        let mut with_collapsed = t.clone();
        with_collapsed.push([0, 0, 1]);
        let mut solids = Solids::default();
        solids.add_instance(&p, &t, false);
        solids.add_instance(&p, &with_collapsed, false);
        assert_eq!(solids.count(), 2);
        assert_eq!(solids.solid_of[0], 0);
        assert_eq!(solids.solid_of[t.len()], 1);
        assert_eq!(solids.solid_of[2 * t.len()], NONE);
    }
}
