//! Corner sprites: the sphere patch where three convex fillets of one
//! radius meet at a vertex, the corner of a rolling-ball blend (Blender's
//! Bevel makes exactly this sphere octant at a cube corner, physics notes
//! §5), its concave twin where three coves meet, and the saddles where
//! fillets of both kinds meet.
//!
//! At vertex P with faces of unit normals n1, n2, n3, the ball of radius r
//! that touches the three planes from inside has its centre C at
//! nᵢ·(C − P) = −r; the patch is the sphere |X − C| = r over the normals N
//! of the spherical triangle (n1, n2, n3), X = C + r N. Each fillet, a
//! cylinder of the same radius, ends in the plane through C across its
//! edge, in the great-circle arc between its faces' normals: the patch's
//! boundary. The fillets are cut back to there (at a cube corner that is
//! where [`super::splat::trims`] cuts them anyway). Three coves meet in
//! the sphere about a centre r outside each face, X = C − r N. Where two
//! fillets along a face meet a third of the other kind square to it, the
//! ball rolls round the third's axis and the patch is a torus
//! ([`Saddle`]). Fillets of other radii or other valences, or a foot of
//! the centre beyond an edge's middle, get no patch.
//!
//! A pixel receives, per light, E r² ∫ G f(L, V; N)(N·L)(N·V) dΩ over the
//! part of the patch it sees: E the light's irradiance, f the faces' BSDF,
//! G = [`Camera::area_scale`] (pixels² per unit area facing the viewer),
//! all taken at each point's own position. The integral runs over the flat
//! triangle (n1, n2, n3) projected centrally onto the sphere: its point p
//! has N = p/|p| and dΩ = (n_T·p)/|p|³ dA, n_T the flat triangle's unit
//! normal. Adaptive cubature ([`integrate_over_normals`]): Radon's 7-point
//! rule of degree 5 on each triangle and on its four quarters, whose gap
//! estimates the error; triangles are split in four until each piece is at
//! most half a pixel on screen, those about each light's lobe until they
//! are at most four lobe widths across, and then those with the largest
//! estimates until the estimates add up to at most 1e-3 of the totals (the
//! error measured against closed forms is ≤ 4.9e-5, with the lobe
//! anywhere in the patch). Each piece is splatted over its projected
//! triangle, by exact area over the pixels, where the face pass's buffers
//! show its centre (as for fillets); lights are tested for shadow once per
//! corner, from the patch point nearest the lobe's peak.
//!
//! The patch and the fillets' ends replace a quadrilateral of each face at
//! the vertex: its coverage goes to the cut layer, as the strips' does.

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use std::cell::Cell;

use super::cutaway::CutAway;
use super::splat::{face_b_normal, hidden_behind, EdgeSplats, EndsByVertex, Splat, NOT_SEEN};
use crate::render::coverage::{area, HalfPlane, Polygon};
use crate::render::face::FaceBuffers;
use crate::render::scene::{Camera, Light, Scene, WorldEdge};
use crate::shade::principled::Prepared;

/// The cubature's target for its error estimates, relative to the
/// patch's totals. An estimate is the gap of a coarser sum, so it
/// overestimates: the tests measure errors of 4.9e-5 at most for this
/// target, with the lobe anywhere in the patch, and hold them to 1e-4.
/// (At 1e-4 the sprites cost 3.4 times as much, for errors of 1e-5.)
const CUBATURE_TOLERANCE: f64 = 1e-3;
/// Largest piece on screen, in pixels.
const PIECE_PX: f64 = 0.5;
/// Largest share of a patch's flux times its piece's size on screen, in
/// pixels: how far the splat may misplace the flux.
const SPLAT_TOLERANCE: f64 = 0.003;
/// Nodes about a lobe's peak are split down to this many lobe widths
/// across (at 4, the error estimates see a lobe anywhere in a node: the
/// quarters' points lie at most about a lobe width apart).
const PEAK_WIDTHS: f64 = 4.0;
/// Most pieces of one patch.
const MAX_PIECES: usize = 4096;

/// A corner patch.
#[derive(Clone, Debug)]
pub struct Corner {
    pub vertex: DVec3,
    pub centre: DVec3,
    pub radius: f64,
    /// The three faces' unit normals, the corners of the patch's spherical
    /// triangle of normals.
    pub normals: [DVec3; 3],
    /// One triangle of each face (global id), for visibility and shadows.
    pub tris: [u32; 3],
    pub material: u32,
    /// The parts of the faces the patch replaces, as quadrilaterals
    /// (face index, corners; a triangle repeats a corner): at a sphere
    /// patch each face's P, F1, T, F2 (vertex, the two fillets' ends on
    /// the face's edges, and where the ball touches the face).
    pub face_corners: Vec<(usize, [DVec3; 4])>,
    /// Where two fillets of one kind meet one of the other, the torus
    /// patch that replaces the sphere (`centre` is then its axis point at
    /// the ball centres' height).
    pub saddle: Option<Saddle>,
    /// Three coves: the ball outside the solid, the patch X = C − r N.
    pub concave: bool,
    /// Where each fillet must end for the patch to join it: (edge, end,
    /// distance from the vertex), the foot of the ball's centre on the edge.
    pub trims: [(usize, usize, f64); 3],
}

impl Corner {
    /// The patch's own faces, as [`hidden_behind`] takes them.
    fn own(&self) -> [(u32, DVec3); 3] {
        [0, 1, 2].map(|i| (self.tris[i], self.normals[i]))
    }
}

/// The corner patches of `edges` (with their ends by vertex,
/// [`super::splat::ends_by_vertex`]), in vertex order.
pub fn find_corners(edges: &[WorldEdge], by_vertex: &EndsByVertex) -> Vec<Corner> {
    by_vertex
        .runs
        .par_iter()
        .filter(|&&(lo, hi)| hi - lo == 3)
        .filter_map(|&(lo, hi)| {
            let at: Vec<(usize, usize)> = by_vertex.ends[lo as usize..hi as usize]
                .iter()
                .map(|&id| (id as usize / 2, id as usize % 2))
                .collect();
            corner_at(edges, &at)
        })
        .collect()
}

/// The patch where the three edge ends `at` (edge, end) meet, if they
/// make one.
fn corner_at(edges: &[WorldEdge], at: &[(usize, usize)]) -> Option<Corner> {
    let first = &edges[at[0].0];
    let r = first.radius;
    if r <= 0.0 {
        return None;
    }
    for &(i, _) in at {
        if (edges[i].radius - r).abs() > 1e-6 * r {
            return None;
        }
    }
    // Three convex fillets: the ball inside, X = C + r N; three coves: the
    // ball outside, X = C − r N (s = −1); one or two coves: a saddle.
    let s = match at.iter().filter(|&&(i, _)| edges[i].concave).count() {
        0 => 1.0,
        3 => -1.0,
        _ => return saddle_at(edges, at),
    };
    let vertex = if at[0].1 == 0 { first.p0 } else { first.p1 };
    // The faces: the distinct normals among the edges' two each.
    let mut normals: Vec<(DVec3, u32)> = Vec::with_capacity(3);
    let mut face_of = |n: DVec3, tri: u32| -> Option<usize> {
        if let Some(k) = normals.iter().position(|&(m, _)| m.dot(n) > 1.0 - 1e-6) {
            return Some(k);
        }
        (normals.len() < 3).then(|| {
            normals.push((n, tri));
            normals.len() - 1
        })
    };
    let mut sides = [[0usize; 2]; 3];
    for (k, &(i, _)) in at.iter().enumerate() {
        let e = &edges[i];
        sides[k] = [
            face_of(e.u, e.faces[0])?,
            face_of(face_b_normal(e), e.faces[1])?,
        ];
        if sides[k][0] == sides[k][1] {
            return None;
        }
    }
    if normals.len() != 3 {
        return None;
    }
    let n = [normals[0].0, normals[1].0, normals[2].0];
    // nᵢ·C = nᵢ·P − s r.
    let m = DMat3::from_cols(n[0], n[1], n[2]).transpose();
    if m.determinant().abs() < 1e-6 {
        return None;
    }
    let rhs =
        DVec3::new(n[0].dot(vertex), n[1].dot(vertex), n[2].dot(vertex)) - DVec3::splat(s * r);
    let centre = m.inverse() * rhs;
    // Each fillet ends where the ball's centre projects onto its edge: the
    // plane across the edge through C cuts the fillet's cylinder in the
    // ball's own great circle there. An end beyond the edge's middle (or
    // behind the vertex) would overlap the other end: no patch.
    let mut dirs = [DVec3::ZERO; 3];
    let mut trims = [(0usize, 0usize, 0.0); 3];
    for (k, &(i, end)) in at.iter().enumerate() {
        let e = &edges[i];
        let other = if end == 0 { e.p1 } else { e.p0 };
        dirs[k] = (other - vertex).try_normalize()?;
        let foot = (centre - vertex).dot(dirs[k]);
        if foot <= 0.0 || foot > 0.5 * (other - vertex).length() {
            return None;
        }
        trims[k] = (i, end, foot);
    }
    // Face f between the two edges that border it: the patch and the ends
    // of those two fillets replace its corner P, F1, T, F2, with F_k the
    // fillet's end on its edge and T = C + r n_f where the ball touches the
    // face (on both fillets' tangent lines, across from F1 and F2).
    let mut face_corners = Vec::with_capacity(3);
    for f in 0..3 {
        let bordering: Vec<usize> = (0..3).filter(|&k| sides[k].contains(&f)).collect();
        let [k1, k2] = bordering[..] else {
            return None;
        };
        let end_of = |k: usize| vertex + dirs[k] * trims[k].2;
        face_corners.push((f, [vertex, end_of(k1), centre + s * r * n[f], end_of(k2)]));
    }
    Some(Corner {
        vertex,
        centre,
        radius: r,
        normals: n,
        tris: [normals[0].1, normals[1].1, normals[2].1],
        material: first.material,
        face_corners,
        trims,
        saddle: None,
        concave: s < 0.0,
    })
}

/// The blend where two fillets along a face F meet a third of the other
/// kind, square to F, at a vertex: the rolling ball travels round the
/// third fillet's axis on a circle of radius 2r, and its surface is a
/// quarter of that torus (major radius 2r, tube radius r). Two cases:
/// - the ball inside the solid (`sign` −1): two convex fillets of F's
///   outline meet at a concave corner of it, the third a cove (a gear's
///   tooth roots, an L-bracket's inner corner); the ball runs r below F
///   and r inside the cove, and the patch is the torus's inner quarter,
///   of negative curvature;
/// - the ball outside (`sign` +1): two coves along F meet at a convex
///   edge standing on F (the foot of a boss); the ball runs r above F,
///   r outside that edge's fillet, and the patch is the torus's lower
///   outer quarter.
///
/// With h(ψ) = cos ψ n1 + sin ψ w, turning from the first side face's
/// normal n1 to the second's n2 (w ⊥ n1 in their plane), s the sign, and
/// t from 0 (where the patch meets the third fillet's end) to π/2 (where
/// it meets F):
///   N(ψ, t) = cos t h(ψ) + sin t n_F,
///   X(ψ, t) = A + s r (2 − cos t) h(ψ) − s r sin t n_F,
///   dA = r² (2 − cos t) dψ dt,
/// A being the axis point at the ball centres' height. At ψ = 0 the patch
/// is the first fillet's end cross-section (the quarter circle of normals
/// n1 → n_F about its axis A + 2 s r n1), at ψ = θ the second's, and at
/// t = 0 the third fillet's end, r from F.
#[derive(Clone, Copy, Debug)]
pub struct Saddle {
    /// A, the third fillet's axis at the ball centres' height.
    pub axis: DVec3,
    /// n_F, the face the two fillets run along (the torus's axis
    /// direction).
    pub up: DVec3,
    /// n1 and w: h(ψ) = cos ψ n1 + sin ψ w.
    pub start: DVec3,
    pub across: DVec3,
    /// θ, the third fillet's turning angle (n1 to n2).
    pub sweep: f64,
    pub radius: f64,
    /// −1 with the ball inside the solid, +1 outside.
    pub sign: f64,
}

impl Saddle {
    fn h(&self, psi: f64) -> DVec3 {
        let (sin, cos) = super::trig::sin_cos(psi);
        cos * self.start + sin * self.across
    }

    /// N(ψ, t).
    pub fn normal(&self, psi: f64, t: f64) -> DVec3 {
        self.frame(psi, t).1
    }

    /// X(ψ, t).
    pub fn point(&self, psi: f64, t: f64) -> DVec3 {
        self.frame(psi, t).0
    }

    /// X(ψ, t), N(ψ, t) and dA / (dψ dt) together (each sine and cosine
    /// taken once).
    pub fn frame(&self, psi: f64, t: f64) -> (DVec3, DVec3, f64) {
        self.frame_of(super::trig::sin_cos(psi), super::trig::sin_cos(t))
    }

    /// [`Saddle::frame`] from the sines and cosines of ψ and t.
    fn frame_of(
        &self,
        (sin_psi, cos_psi): (f64, f64),
        (sin_t, cos_t): (f64, f64),
    ) -> (DVec3, DVec3, f64) {
        let h = cos_psi * self.start + sin_psi * self.across;
        let sr = self.sign * self.radius;
        (
            self.axis + sr * (2.0 - cos_t) * h - sr * sin_t * self.up,
            cos_t * h + sin_t * self.up,
            self.radius * self.radius * (2.0 - cos_t),
        )
    }

    /// dA / (dψ dt) at t.
    pub fn area_element(&self, t: f64) -> f64 {
        self.frame(0.0, t).2
    }
}

/// The saddle patch ([`Saddle`]) where the edge ends `at` meet: two
/// fillets of one kind on one face F and a third of the other kind
/// between their other faces S1 and S2, all of one radius, the third edge
/// square to F and leaving the vertex away from the ball's side (into the
/// solid for a cove, out of F for a convex edge), each fillet's end inside
/// its edge's first half. The two fillets along F end on the planes
/// through the third's axis across them (r from the vertex at a
/// right-angled corner), the third r from F. Anything else gets no patch.
fn saddle_at(edges: &[WorldEdge], at: &[(usize, usize)]) -> Option<Corner> {
    let first = &edges[at[0].0];
    let r = first.radius;
    let vertex = if at[0].1 == 0 { first.p0 } else { first.p1 };
    let normals_of = |i: usize| {
        let e = &edges[i];
        [(e.u, e.faces[0]), (face_b_normal(e), e.faces[1])]
    };
    let same = |a: DVec3, b: DVec3| a.dot(b) > 1.0 - 1e-6;
    // The odd one out: the only concave edge, or the only convex one.
    let concave = at.iter().filter(|&&(i, _)| edges[i].concave).count();
    let (odd_concave, sign) = match concave {
        1 => (true, -1.0),
        2 => (false, 1.0),
        _ => return None,
    };
    let k = at
        .iter()
        .position(|&(i, _)| edges[i].concave == odd_concave)?;
    let third = at[k];
    let along: Vec<(usize, usize)> = (0..3).filter(|&j| j != k).map(|j| at[j]).collect();
    let [a, b] = along[..] else {
        return None;
    };
    let (fa, fb) = (normals_of(a.0), normals_of(b.0));
    // F: the face the two fillets along it share.
    let (face_f, side_a, side_b) = [(0, 0), (0, 1), (1, 0), (1, 1)]
        .into_iter()
        .find(|&(i, j)| same(fa[i].0, fb[j].0))
        .map(|(i, j)| (fa[i], fa[1 - i], fb[1 - j]))?;
    // The third lies between their other faces.
    let fc = normals_of(third.0);
    let between = (same(fc[0].0, side_a.0) && same(fc[1].0, side_b.0))
        || (same(fc[0].0, side_b.0) && same(fc[1].0, side_a.0));
    if !between || same(side_a.0, side_b.0) {
        return None;
    }
    let (up, n1, n2) = (face_f.0, side_a.0, side_b.0);
    let end_dir = |&(i, end): &(usize, usize)| {
        let e = &edges[i];
        let other = if end == 0 { e.p1 } else { e.p0 };
        ((other - vertex).try_normalize(), (other - vertex).length())
    };
    // The third edge leaves the vertex square to F, away from the ball.
    let (Some(third_dir), third_len) = end_dir(&third) else {
        return None;
    };
    if third_dir.dot(sign * up) < 1.0 - 1e-6 || r > 0.5 * third_len {
        return None;
    }
    // A: nᵢ·(A − P) = −s r (the third fillet's axis) and
    // n_F·(A − P) = s r (the ball centres' height).
    let m = DMat3::from_cols(n1, n2, up).transpose();
    if m.determinant().abs() < 1e-6 {
        return None;
    }
    let sr = sign * r;
    let rhs = DVec3::new(
        n1.dot(vertex) - sr,
        n2.dot(vertex) - sr,
        up.dot(vertex) + sr,
    );
    let axis = m.inverse() * rhs;
    let across = (n2 - n1.dot(n2) * n1).try_normalize()?;
    let sweep = n1.dot(n2).clamp(-1.0, 1.0).acos();
    // Each fillet along F ends on the plane through the axis across its
    // edge, at F1 = A_F + s r n1 on the edge (A_F = A − s r n_F, the axis
    // in F's plane).
    let axis_f = axis - sr * up;
    let mut trims = [(0usize, 0usize, 0.0); 3];
    let mut ends = [DVec3::ZERO; 2];
    for (j, (&(i, end), n)) in [(a, n1), (b, n2)].iter().map(|(e, n)| (e, *n)).enumerate() {
        let (Some(dir), len) = end_dir(&(i, end)) else {
            return None;
        };
        let foot_point = axis_f + sr * n;
        let foot = (foot_point - vertex).dot(dir);
        // On the edge's line, inside its first half.
        if foot <= 0.0
            || foot > 0.5 * len
            || (foot_point - vertex - foot * dir).length() > 1e-6 * r.max(len)
        {
            return None;
        }
        trims[j] = (i, end, foot);
        ends[j] = foot_point;
    }
    trims[2] = (third.0, third.1, r);
    let saddle = Saddle {
        axis,
        up,
        start: n1,
        across,
        sweep,
        radius: r,
        sign,
    };
    // What the patch replaces: on each side face the rectangle from the
    // vertex to its fillet's end and r along the third edge; on F the
    // region between the vertex, the fillets' ends and the arc where the
    // torus meets F (radius 2r about A_F), as a fan of triangles from the
    // vertex.
    let along_third = sr * up;
    let mut face_corners = vec![
        (
            1,
            [vertex, ends[0], ends[0] + along_third, vertex + along_third],
        ),
        (
            2,
            [vertex, ends[1], ends[1] + along_third, vertex + along_third],
        ),
    ];
    const ARC: usize = 8;
    let rim: Vec<DVec3> = std::iter::once(ends[0])
        .chain((0..=ARC).map(|k| axis_f + 2.0 * sr * saddle.h(sweep * k as f64 / ARC as f64)))
        .chain(std::iter::once(ends[1]))
        .collect();
    for pair in rim.windows(2) {
        face_corners.push((0, [vertex, pair[0], pair[1], vertex]));
    }
    Some(Corner {
        vertex,
        centre: axis,
        radius: r,
        normals: [up, n1, n2],
        tris: [face_f.1, side_a.1, side_b.1],
        material: first.material,
        face_corners,
        trims,
        saddle: Some(saddle),
        concave: false,
    })
}

/// Radon's 7-point rule of degree 5 on a triangle: barycentric
/// coordinates and weights (summing to 1).
fn radon_rule() -> [([f64; 3], f64); 7] {
    let s = 15f64.sqrt();
    let (a1, b1, w1) = (
        (6.0 - s) / 21.0,
        (9.0 + 2.0 * s) / 21.0,
        (155.0 - s) / 1200.0,
    );
    let (a2, b2, w2) = (
        (6.0 + s) / 21.0,
        (9.0 - 2.0 * s) / 21.0,
        (155.0 + s) / 1200.0,
    );
    [
        ([1.0 / 3.0; 3], 9.0 / 40.0),
        ([a1, a1, b1], w1),
        ([a1, b1, a1], w1),
        ([b1, a1, a1], w1),
        ([a2, a2, b2], w2),
        ([a2, b2, a2], w2),
        ([b2, a2, a2], w2),
    ]
}

/// Specular (3), diffuse (3) and coverage: what a piece of patch sends.
pub type Sums = [f64; 7];

/// The flux of one corner patch, as splats.
pub(super) fn draw_corner(
    scene: &Scene,
    occluders: &CutAway,
    faces: &FaceBuffers,
    material: &Prepared,
    corner: &Corner,
) -> Vec<Splat> {
    let (own, last_judged) = (corner.own(), Cell::new(NOT_SEEN));
    if surely_hidden(scene, occluders, faces, corner, &own, &last_judged) {
        return Vec::new();
    }
    draw_corner_in_full(scene, occluders, faces, material, corner)
}

/// The material of a corner patch: `corner.material` (its first edge's),
/// or, where that edge's material varies over the surface (textures,
/// vertex colours), the mean of its three faces' at the corner's vertex,
/// prepared from the file's material. Also its emission.
pub(super) fn corner_material<'p>(
    scene: &Scene,
    prepared: &'p [Prepared],
    corner: &Corner,
) -> (std::borrow::Cow<'p, Prepared>, [f64; 3]) {
    let plain = || {
        (
            std::borrow::Cow::Borrowed(&prepared[corner.material as usize]),
            scene.materials[corner.material as usize].emission,
        )
    };
    let Some(m) = scene.edges[corner.trims[0].0].textured_material else {
        return plain();
    };
    let at: Vec<_> = corner
        .tris
        .iter()
        .filter_map(|&tri| scene.material_at_point(m, tri, corner.vertex))
        .collect();
    let Some(&first) = at.first() else {
        return plain();
    };
    let n = at.len() as f64;
    let mut mean = first;
    for k in 0..3 {
        mean.base_color[k] = at.iter().map(|x| x.base_color[k]).sum::<f64>() / n;
        mean.emission[k] = at.iter().map(|x| x.emission[k]).sum::<f64>() / n;
    }
    mean.metallic = at.iter().map(|x| x.metallic).sum::<f64>() / n;
    mean.roughness = at.iter().map(|x| x.roughness).sum::<f64>() / n;
    let factors = &scene.materials[m as usize];
    (
        std::borrow::Cow::Owned(prepared[m as usize].at(factors, &mean)),
        mean.emission,
    )
}

/// [`draw_corner`] without the test that skips a hidden patch.
fn draw_corner_in_full(
    scene: &Scene,
    occluders: &CutAway,
    faces: &FaceBuffers,
    material: &Prepared,
    corner: &Corner,
) -> Vec<Splat> {
    let cam = &scene.camera;
    let mut out = EdgeSplats::new();
    let (r, centre) = (corner.radius, corner.centre);
    let Some(mid) = cam.project(centre) else {
        return out.splats;
    };
    // Pixels per world unit at the corner.
    let px = cam.area_scale(centre).sqrt();
    let margin = 2.0 * r * px + 2.0;
    if mid.0 < -margin
        || mid.1 < -margin
        || mid.0 > cam.width as f64 + margin
        || mid.1 > cam.height as f64 + margin
    {
        return out.splats;
    }
    // The patch's own faces, and the last triangle judged against them.
    let (own, last_judged) = (corner.own(), Cell::new(NOT_SEEN));
    let screen = |x: DVec3| cam.project(x).map(|p| [p.0, p.1]);
    let seen = |at: (f64, f64, f64)| {
        hidden_behind(scene, faces, &own, &[], corner.vertex, at, &last_judged)
            .is_none_or(|tri| occluders.seen_past_cut(scene, tri, at, &corner.tris))
    };
    // The lights' lobes peak where N is their half vector (at the
    // patch's centre), a lobe width across.
    let width = material.lobe_width(1e-3);
    let view = cam.view_direction(centre);
    let peaks_of = |lit: &[&Light]| -> Vec<(DVec3, f64)> {
        lit.iter()
            .filter_map(|light| light.incident(centre))
            .filter_map(|inc| (inc.to_light + view).try_normalize())
            .map(|h| (h, width))
            .collect()
    };
    if let Some(saddle) = &corner.saddle {
        let lit = saddle_lights(scene, occluders, corner, saddle);
        let peaks = peaks_of(&lit);
        draw_saddle(cam, material, saddle, &lit, &peaks, px, &seen, &mut out);
    } else {
        // X = C + s r N, s = −1 for three coves.
        let sr = if corner.concave { -r } else { r };
        let [n1, n2, n3] = corner.normals;

        // N lies in the spherical triangle when it is on the inner side of
        // each great circle through two of its corners.
        let orientation = n1.dot(n2.cross(n3)).signum();
        let inside = |n: DVec3| {
            [(n1, n2), (n2, n3), (n3, n1)]
                .iter()
                .all(|&(a, b)| orientation * n.dot(a.cross(b)) >= 0.0)
                && n.dot(n1 + n2 + n3) > 0.0
        };
        // Lights, each tested for shadow once, from the patch point whose
        // normal is its half vector, or else the nearest of the triangle's
        // corners, edge midpoints and centre.
        let lit = lights_reaching(scene, occluders, corner, centre, |h, l| {
            let best = if inside(h) {
                h
            } else {
                [
                    n1,
                    n2,
                    n3,
                    (n1 + n2).normalize(),
                    (n2 + n3).normalize(),
                    (n3 + n1).normalize(),
                    (n1 + n2 + n3).normalize(),
                ]
                .into_iter()
                .max_by(|a, b| a.dot(h).total_cmp(&b.dot(h)))
                .unwrap_or(n1)
            };
            // A convex patch lies inside the sharp corner: start where the
            // ray leaves it, through the first of the faces' planes it
            // crosses (the corner being convex, it meets none of them
            // again). A concave one lies in front of all three.
            let x = centre + best * sr;
            let exit = corner
                .normals
                .iter()
                .filter(|n| !corner.concave && n.dot(l) > 0.0)
                .map(|n| -(x - corner.vertex).dot(*n) / n.dot(l))
                .fold(f64::INFINITY, f64::min);
            (x, if exit.is_finite() { exit.max(0.0) } else { 0.0 })
        });

        // What the patch sends per unit solid angle of normals, at normal n.
        let integrand = |n: [DVec3; 4]| -> [Sums; 4] {
            let x = n.map(|n| centre + sr * n);
            patch_sums4(cam, material, &lit, x, n, |k| cam.area_scale(x[k]) * r * r)
        };
        let leaves = integrate_over_normals(corner.normals, &integrand, r * px, &peaks_of(&lit));
        // Splat each visible piece in a deterministic order: over its projected
        // triangle, by exact area.
        for (t, s) in &leaves {
            if s.iter().all(|&v| v == 0.0) {
                continue;
            }
            let n = ((t[0] + t[1] + t[2]) / 3.0).normalize();
            let Some(at) = cam.project(centre + sr * n) else {
                continue;
            };
            if !seen(at) {
                continue;
            }
            let corners = t.map(|p| screen(centre + sr * p.normalize()));
            let [Some(a), Some(b), Some(c)] = corners else {
                continue;
            };
            out.begin_step();
            spread_triangle([a, b, c], [at.0, at.1], cam, |pixel, frac| {
                add_share(&mut out, pixel, s, frac)
            });
        }
    }
    // The faces' corners the patch replaces, seen from their front: each
    // quadrilateral in q × q cells, each cell's projection (two triangles)
    // added to the cut layer by its exact area in each pixel, where the
    // face pass sees the cell's centre.
    for &(f, ref quad) in &corner.face_corners {
        let normal = corner.normals[f];
        let [q0, q1, q2, q3] = *quad;
        if normal.dot(cam.view_direction(q0)) <= 0.0 {
            continue;
        }
        let size = (q1 - q0).length().max((q3 - q0).length()) * px;
        let q = ((size / PIECE_PX).ceil() as usize).clamp(1, 64);
        let at_uv = |u: f64, v: f64| {
            q0 * ((1.0 - u) * (1.0 - v))
                + q1 * (u * (1.0 - v))
                + q2 * (u * v)
                + q3 * ((1.0 - u) * v)
        };
        let du = 1.0 / q as f64;
        for i in 0..q {
            for j in 0..q {
                let (u, v) = (i as f64 * du, j as f64 * du);
                let Some(at) = cam.project(at_uv(u + 0.5 * du, v + 0.5 * du)) else {
                    continue;
                };
                if hidden_behind(scene, faces, &own, &[], corner.vertex, at, &last_judged).is_some()
                {
                    continue;
                }
                let cell = [(u, v), (u + du, v), (u + du, v + du), (u, v + du)]
                    .map(|(a, b)| screen(at_uv(a, b)));
                let [Some(c0), Some(c1), Some(c2), Some(c3)] = cell else {
                    continue;
                };
                out.begin_step();
                for tri in [[c0, c1, c2], [c0, c2, c3]] {
                    let area = triangle_area(tri);
                    spread_triangle(tri, [at.0, at.1], cam, |pixel, frac| {
                        out.add(pixel, [0.0; 3], [0.0; 3], 0.0, area * frac);
                    });
                }
            }
        }
    }
    out.splats
}

/// Largest screen box, in base-sample cells, that [`surely_hidden`]
/// looks over: a larger patch is drawn without the test.
const HIDDEN_TEST_CELLS: usize = 64;

/// Whether the face pass's buffers hide every point of `corner` that
/// [`draw_corner`] would test (the patch's pieces and the face corners it
/// cuts), so that its cubature and shadow rays can be skipped without
/// changing a pixel. The patch lies within its ball's box (a saddle,
/// within 3r of its axis point: |X − A| ≤ √5 r) and the face corners
/// within their quadrilaterals. Every base-sample cell that their
/// projections' screen box meets must see a triangle nearer than the
/// nearest point of them ([`hidden_behind`] at that depth: it hides a
/// farther point too) on whose plane no convex fillet's strip lies behind
/// the box ([`CutAway::no_strip_behind`]: the sight past a cut-away corner,
/// [`CutAway::seen_past_cut`], is then false there whatever the depth).
/// Cells outside the frame hide what they hold, as they do for the pieces.
fn surely_hidden(
    scene: &Scene,
    occluders: &CutAway,
    faces: &FaceBuffers,
    corner: &Corner,
    own: &[(u32, DVec3)],
    last_judged: &Cell<(u32, bool)>,
) -> bool {
    let cam = &scene.camera;
    let reach = corner.radius * if corner.saddle.is_some() { 3.0 } else { 1.0 };
    let pad = DVec3::splat(reach);
    let ball = crate::render::solids::box_corners(corner.centre - pad, corner.centre + pad);
    let quads = corner.face_corners.iter().flat_map(|(_, quad)| *quad);
    let (mut lo, mut hi, mut nearest) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2], f64::INFINITY);
    for p in ball.into_iter().chain(quads) {
        let Some((x, y, depth)) = cam.project(p) else {
            return false;
        };
        (lo, hi) = ([lo[0].min(x), lo[1].min(y)], [hi[0].max(x), hi[1].max(y)]);
        nearest = nearest.min(depth);
    }
    let n = faces.base as f64;
    let cells = |lo: f64, hi: f64, size: usize| {
        let first = (lo * n).floor().max(0.0) as usize;
        let end = ((hi * n).floor() + 1.0).min(size as f64 * n).max(0.0) as usize;
        first..end.max(first)
    };
    let (columns, rows) = (
        cells(lo[0], hi[0], cam.width),
        cells(lo[1], hi[1], cam.height),
    );
    if columns.len() * rows.len() > HIDDEN_TEST_CELLS {
        return false;
    }
    let rect = [lo[0], hi[0], lo[1], hi[1]];
    rows.flat_map(|j| columns.clone().map(move |i| (i, j)))
        .all(|(i, j)| {
            let at = ((i as f64 + 0.5) / n, (j as f64 + 0.5) / n, nearest);
            match hidden_behind(scene, faces, own, &[], corner.vertex, at, last_judged) {
                None => false,
                Some(tri) => occluders.no_strip_behind(scene, tri, rect),
            }
        })
}

/// What four patch points X of normals n send: specular and diffuse flux
/// (E f (N·L)(N·V) g per light in `lit`) and coverage ((N·V) g), with g
/// (`area`) their projected area per unit of the cubature's measure.
/// The BSDF takes the four at a time ([`Prepared::eval_cos_split4`]; the
/// cos^k lobe one by one).
fn patch_sums4(
    cam: &Camera,
    material: &Prepared,
    lit: &[&Light],
    x: [DVec3; 4],
    n: [DVec3; 4],
    area: impl Fn(usize) -> f64,
) -> [Sums; 4] {
    let mut out = [[0.0; 7]; 4];
    let v = x.map(|x| cam.view_direction(x));
    let nv: [f64; 4] = std::array::from_fn(|k| n[k].dot(v[k]));
    if nv.iter().all(|&c| c <= 0.0) {
        return out;
    }
    let g: [f64; 4] = std::array::from_fn(|k| if nv[k] > 0.0 { area(k) } else { 0.0 });
    for k in (0..4).filter(|&k| nv[k] > 0.0) {
        out[k][6] = g[k] * nv[k];
    }
    for light in lit {
        let (mut nl, mut nh, mut hl) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        let mut irradiance = [[0.0; 3]; 4];
        for k in (0..4).filter(|&k| nv[k] > 0.0) {
            let Some(inc) = light.incident(x[k]) else {
                continue;
            };
            let l = inc.to_light;
            nl[k] = n[k].dot(l);
            if nl[k] <= 0.0 {
                continue;
            }
            let h = (l + v[k]).normalize();
            (nh[k], hl[k]) = (n[k].dot(h), h.dot(l));
            irradiance[k] = inc.irradiance;
        }
        let lit_lanes: [bool; 4] = std::array::from_fn(|k| nl[k] > 0.0 && nv[k] > 0.0);
        if !lit_lanes.contains(&true) {
            continue;
        }
        let lanes = material.eval_cos_split4(nl, nv, nh, hl).unwrap_or_else(|| {
            let mut d = [[0.0; 4]; 3];
            let mut s = [[0.0; 4]; 3];
            for k in (0..4).filter(|&k| lit_lanes[k]) {
                let (dk, sk) = material
                    .setup(nv[k])
                    .eval_cos_split(nl[k], nv[k], nh[k], hl[k]);
                for c in 0..3 {
                    (d[c][k], s[c][k]) = (dk[c], sk[c]);
                }
            }
            (d, s)
        });
        let (d, s) = lanes;
        for k in (0..4).filter(|&k| lit_lanes[k]) {
            for c in 0..3 {
                out[k][c] += g[k] * nv[k] * irradiance[k][c] * s[c][k];
                out[k][3 + c] += g[k] * nv[k] * irradiance[k][c] * d[c][k];
            }
        }
    }
    out
}

/// The lights that reach a saddle patch, each tested once from the patch
/// point whose normal is nearest its half vector. The ray starts where it
/// leaves the sharp solid about the vertex: the bevel cut away the faces
/// it would cross before.
fn saddle_lights<'a>(
    scene: &'a Scene,
    occluders: &CutAway,
    corner: &Corner,
    saddle: &Saddle,
) -> Vec<&'a Light> {
    let mid = saddle.point(0.5 * saddle.sweep, std::f64::consts::FRAC_PI_4);
    let [up, n1, n2] = corner.normals;
    lights_reaching(scene, occluders, corner, mid, |h, l| {
        let t = h.dot(up).clamp(0.0, 1.0).asin();
        let psi = h
            .dot(saddle.across)
            .atan2(h.dot(saddle.start))
            .clamp(0.0, saddle.sweep);
        let x = saddle.point(psi, t);
        let off = |n: DVec3| (x - corner.vertex).dot(n);
        let leave = |n: DVec3| {
            if off(n) >= 0.0 {
                0.0
            } else if n.dot(l) > 0.0 {
                -off(n) / n.dot(l)
            } else {
                f64::INFINITY
            }
        };
        // The sharp solid about the vertex: below F and behind S1 or S2
        // (the ball inside), or behind both (outside: F is where the
        // solid's other part begins, and the patch lies above it).
        let exit = if saddle.sign < 0.0 {
            leave(up).min(leave(n1).max(leave(n2)))
        } else {
            leave(n1).min(leave(n2))
        };
        (x, if exit.is_finite() { exit } else { 0.0 })
    })
}

/// The lights that reach a corner patch, seen from its point `at`: each
/// tested with one shadow ray, from the patch point `aim(h, l)` picks for
/// the light's half vector h and direction l, starting `exit` along l
/// from it (where the ray leaves the sharp solid).
fn lights_reaching<'a>(
    scene: &'a Scene,
    occluders: &CutAway,
    corner: &Corner,
    at: DVec3,
    aim: impl Fn(DVec3, DVec3) -> (DVec3, f64),
) -> Vec<&'a Light> {
    let eps = 1e-6 * scene.extent;
    let view = scene.camera.view_direction(at);
    scene
        .lights
        .iter()
        .filter(|light| {
            let Some(inc) = light.incident(at) else {
                return false;
            };
            let Some(h) = (inc.to_light + view).try_normalize() else {
                return false;
            };
            let l = inc.to_light;
            let (x, exit) = aim(h, l);
            let origin = x + l * (exit + eps);
            let reach = if inc.distance.is_finite() {
                inc.distance - exit - 2.0 * eps
            } else {
                f64::INFINITY
            };
            reach <= 0.0 || !occluders.occluded(origin, l, reach, &corner.tris)
        })
        .collect()
}

/// Radon's 7-point rule of degree 5 on the square (Stroud's C2 5-1), on
/// [0, 1]²: the centre (weight 2/7), (½, ½ ± ½√(14/15)) (5/63 each) and
/// (½ ± ½√(3/5), ½ ± ½√(1/3)) (5/36 each), weights summing to 1. Exact
/// for x^a y^b, a + b ≤ 5; two points fewer than the 3 × 3 product rule.
fn square_rule() -> [(f64, f64, f64); 7] {
    let (r, s, t) = (
        0.5 * (14.0f64 / 15.0).sqrt(),
        0.5 * 0.6f64.sqrt(),
        0.5 * (1.0f64 / 3.0).sqrt(),
    );
    [
        (0.5, 0.5, 2.0 / 7.0),
        (0.5, 0.5 - r, 5.0 / 63.0),
        (0.5, 0.5 + r, 5.0 / 63.0),
        (0.5 - s, 0.5 - t, 5.0 / 36.0),
        (0.5 + s, 0.5 - t, 5.0 / 36.0),
        (0.5 - s, 0.5 + t, 5.0 / 36.0),
        (0.5 + s, 0.5 + t, 5.0 / 36.0),
    ]
}

/// Draw a saddle patch ([`Saddle`]): its parameter rectangle
/// [0, θ] × [0, π/2] integrated by Radon's 7-point rule (degree 5),
/// refined by [`adaptive_cubature`] as the sphere patches are,
/// about `peaks` (the lights' lobes). Each cell visible at its centre is
/// splatted over its projected quadrilateral by exact area.
#[allow(clippy::too_many_arguments)]
fn draw_saddle(
    cam: &Camera,
    material: &Prepared,
    saddle: &Saddle,
    lit: &[&Light],
    peaks: &[(DVec3, f64)],
    px: f64,
    seen: &dyn Fn((f64, f64, f64)) -> bool,
    out: &mut EdgeSplats,
) {
    let r = saddle.radius;
    let at = |points: [SaddlePoint; 4]| {
        let (x, n) = (points.map(|p| p.0), points.map(|p| p.1));
        patch_sums4(cam, material, lit, x, n, |k| {
            cam.area_scale(x[k]) * points[k].2
        })
    };
    let root = ([0.0, saddle.sweep], [0.0, std::f64::consts::FRAC_PI_2]);
    let cells = saddle_cubature(saddle, root, &at, px * r, peaks);
    let screen = |psi: f64, t: f64| cam.project(saddle.point(psi, t)).map(|p| [p.0, p.1]);
    for ((psi, t), s) in cells {
        if s.iter().all(|&v| v == 0.0) {
            continue;
        }
        let (pm, tm) = (0.5 * (psi[0] + psi[1]), 0.5 * (t[0] + t[1]));
        let Some(centre) = cam.project(saddle.point(pm, tm)) else {
            continue;
        };
        if !seen(centre) {
            continue;
        }
        let quad = [(0, 0), (1, 0), (1, 1), (0, 1)].map(|(i, j)| screen(psi[i], t[j]));
        let [Some(q0), Some(q1), Some(q2), Some(q3)] = quad else {
            continue;
        };
        let halves = [[q0, q1, q2], [q0, q2, q3]];
        let areas = halves.map(triangle_area);
        let whole = areas[0] + areas[1];
        out.begin_step();
        for (tri, a) in halves.into_iter().zip(areas) {
            let part = if whole > 0.0 { a / whole } else { 0.5 };
            spread_triangle(tri, [centre.0, centre.1], cam, |pixel, frac| {
                add_share(out, pixel, &s, part * frac)
            });
        }
    }
}

/// ∫∫ `integrand` dψ dt over a saddle's parameter rectangle `root` (the
/// integrand taking four points' frames at a time, [`SaddlePoint`]):
/// Radon's 7-point rule
/// (degree 5, [`square_rule`]), refined by
/// [`adaptive_cubature`] with cells' sizes on screen from `px_r` (pixels
/// per unit length times the radius: a cell's sides are at most 2r dψ
/// across and r dt down) and their widths in normals (dψ at most across,
/// as cos t ≤ 1, and dt down).
fn saddle_cubature(
    saddle: &Saddle,
    root: Rect,
    integrand: &dyn Fn([SaddlePoint; 4]) -> [Sums; 4],
    px_r: f64,
    peaks: &[(DVec3, f64)],
) -> Vec<(Rect, Sums)> {
    // Radon's rule on rectangles: point i of rectangle r, weighted by its
    // rule weight and the rectangle's area in (ψ, t). Its seven points
    // take three values of ψ and five of t: each sine and cosine is taken
    // once per rectangle.
    let square = square_rule();
    // (The values, how many, and each point's; no allocation per patch.)
    let distinct = |of: fn(&(f64, f64, f64)) -> f64| {
        let (mut values, mut count) = ([0.0; 7], 0);
        let index = square.map(|p| {
            let v = of(&p);
            values[..count]
                .iter()
                .position(|&u| u == v)
                .unwrap_or_else(|| {
                    values[count] = v;
                    count += 1;
                    count - 1
                })
        });
        (values, count, index)
    };
    let ((a_values, a_count, a_index), (b_values, b_count, b_index)) =
        (distinct(|p| p.0), distinct(|p| p.1));
    let rule = |rects: &[Rect; 4], used: usize| -> [Sums; 4] {
        // Filled in place: built by value, the 1.8 KB of frames were
        // copied about (5% of the corner patches' time).
        let mut points = [[((DVec3::ZERO, DVec3::ZERO, 0.0), 0.0); 7]; 4];
        let mut trig_psi = [(0.0, 1.0); 7];
        let mut trig_t = [(0.0, 1.0); 7];
        for (cell, &(psi, t)) in points.iter_mut().zip(&rects[..used]) {
            let (dp, dt) = (psi[1] - psi[0], t[1] - t[0]);
            for (trig, &a) in trig_psi.iter_mut().zip(&a_values[..a_count]) {
                *trig = super::trig::sin_cos(psi[0] + a * dp);
            }
            for (trig, &b) in trig_t.iter_mut().zip(&b_values[..b_count]) {
                *trig = super::trig::sin_cos(t[0] + b * dt);
            }
            for (i, point) in cell.iter_mut().enumerate() {
                let frame = saddle.frame_of(trig_psi[a_index[i]], trig_t[b_index[i]]);
                *point = (frame, square[i].2 * dp * dt);
            }
        }
        seven_point_sums(used, |r, i| points[r][i], integrand)
    };
    let size_px = |&(psi, t): &Rect| px_r * (2.0 * (psi[1] - psi[0])).max(t[1] - t[0]);
    let normals = |&(psi, t): &Rect| {
        let centre = saddle.normal(0.5 * (psi[0] + psi[1]), 0.5 * (t[0] + t[1]));
        (centre, (psi[1] - psi[0]).hypot(t[1] - t[0]))
    };
    adaptive_cubature(
        root,
        &Cubature {
            rule: &rule,
            size_px: &size_px,
            normals: &normals,
            peaks,
        },
    )
}

/// A saddle point's [`Saddle::frame`]: X, N and dA / (dψ dt).
type SaddlePoint = (DVec3, DVec3, f64);

/// Add the share `f` of a patch piece's sums `s` to `pixel`.
fn add_share(out: &mut EdgeSplats, pixel: u32, s: &Sums, f: f64) {
    out.add(
        pixel,
        [s[0] * f, s[1] * f, s[2] * f],
        [s[3] * f, s[4] * f, s[5] * f],
        s[6] * f,
        0.0,
    );
}

/// |signed area| of a screen triangle.
fn triangle_area(t: [[f64; 2]; 3]) -> f64 {
    0.5 * ((t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]))
        .abs()
}

/// Spread a screen triangle over the pixels by exact area (each pixel
/// clipped by its three edges): `add(pixel, fraction of the triangle)`.
/// A triangle without area goes whole to the pixel of `centre`.
fn spread_triangle(
    tri: [[f64; 2]; 3],
    centre: [f64; 2],
    cam: &Camera,
    mut add: impl FnMut(u32, f64),
) {
    let (w, h) = (cam.width as i64, cam.height as i64);
    let total = triangle_area(tri);
    if total <= 1e-12 {
        let (x, y) = (centre[0].floor() as i64, centre[1].floor() as i64);
        if (0..w).contains(&x) && (0..h).contains(&y) {
            add((y * w + x) as u32, 1.0);
        }
        return;
    }
    // Counter-clockwise, so that each edge's inside is on its left.
    let [a, b, c] = tri;
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    let [a, b, c] = if cross > 0.0 { [a, b, c] } else { [a, c, b] };
    let lo = |k: usize| a[k].min(b[k]).min(c[k]).floor() as i64;
    let hi = |k: usize| a[k].max(b[k]).max(c[k]).floor() as i64;
    if lo(0) == hi(0) && lo(1) == hi(1) {
        // Within one pixel (as most pieces of a sub-pixel patch are):
        // all of it there, no clipping needed.
        let (x, y) = (lo(0), lo(1));
        if (0..w).contains(&x) && (0..h).contains(&y) {
            add((y * w + x) as u32, 1.0);
        }
        return;
    }
    let mut next = Polygon::unit_square();
    for py in lo(1).max(0)..=hi(1).min(h - 1) {
        for px in lo(0).max(0)..=hi(0).min(w - 1) {
            let local = |p: [f64; 2]| [p[0] - px as f64, p[1] - py as f64];
            let (la, lb, lc) = (local(a), local(b), local(c));
            let mut piece = Polygon::unit_square();
            let mut inside = true;
            for (p, q) in [(la, lb), (lb, lc), (lc, la)] {
                if !piece.clip_into(HalfPlane::left_of(p, q), &mut next) {
                    inside = false;
                    break;
                }
                std::mem::swap(&mut piece, &mut next);
            }
            let part = if inside { area(piece.corners()) } else { 0.0 };
            if part > 0.0 {
                add((py * w + px) as u32, part / total);
            }
        }
    }
}

/// The widest chord of a piece of the normal triangle, on the unit sphere.
fn widest_chord(t: &[DVec3; 3]) -> f64 {
    let (a, b, c) = (t[0].normalize(), t[1].normalize(), t[2].normalize());
    (a - b).length().max((b - c).length()).max((c - a).length())
}

/// ∫ `integrand`(N) dΩ over the spherical triangle of unit normals
/// `corners` (the integrand taking four normals at a time), as pieces
/// (flat triangles of the normals' plane, and their sums): the flat triangle projected centrally onto the sphere, so that
/// its point p has N = p/|p| and dΩ = (n_T·p)/|p|³ dA, n_T the flat
/// triangle's unit normal. Radon's 7-point rule of degree 5, refined by
/// `adaptive_cubature` (`px` pixels per unit chord; `peaks` the lights'
/// lobes, unit normal and angular width).
pub fn integrate_over_normals(
    corners: [DVec3; 3],
    integrand: &dyn Fn([DVec3; 4]) -> [Sums; 4],
    px: f64,
    peaks: &[(DVec3, f64)],
) -> Vec<([DVec3; 3], Sums)> {
    let [n1, n2, n3] = corners;
    let flat_normal = (n2 - n1).cross(n3 - n1).normalize_or_zero();
    // Oriented away from the sphere's centre.
    let flat_normal = if flat_normal.dot(n1) < 0.0 {
        -flat_normal
    } else {
        flat_normal
    };
    let rule = radon_rule();
    // Radon's rule on triangles: point i of triangle t at N = p/|p|,
    // weighted by its rule weight, the flat triangle's area and dΩ/dA.
    let radon = |tris: &[[DVec3; 3]; 4], used: usize| -> [Sums; 4] {
        let areas = tris.map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length());
        let node = |t: usize, i: usize| {
            let (tri, (b, w)) = (&tris[t], rule[i]);
            let p = tri[0] * b[0] + tri[1] * b[1] + tri[2] * b[2];
            let len = p.length();
            let jacobian = flat_normal.dot(p) / (len * len * len);
            (p / len, w * areas[t] * jacobian)
        };
        seven_point_sums(used, node, integrand)
    };
    let normals = |t: &[DVec3; 3]| ((t[0] + t[1] + t[2]).normalize(), widest_chord(t));
    adaptive_cubature(
        corners,
        &Cubature {
            rule: &radon,
            size_px: &|t| px * widest_chord(t),
            normals: &normals,
            peaks,
        },
    )
}

/// The sums of a 7-point rule over the first `used` (1 to 4) of four
/// regions: point i of region r is `node(r, i)`, the integrand's argument
/// there and its weight. The integrand takes the points four at a time;
/// the last batch is padded with the last point, whose repeats are dropped.
fn seven_point_sums<P: Copy>(
    used: usize,
    node: impl Fn(usize, usize) -> (P, f64),
    integrand: &dyn Fn([P; 4]) -> [Sums; 4],
) -> [Sums; 4] {
    let n = 7 * used;
    let mut sums = [[0.0; 7]; 4];
    for batch in 0..n.div_ceil(4) {
        let nodes: [(P, f64); 4] = std::array::from_fn(|k| {
            let j = (4 * batch + k).min(n - 1);
            node(j / 7, j % 7)
        });
        let f = integrand(nodes.map(|(p, _)| p));
        for (k, &(_, w)) in nodes.iter().enumerate() {
            let j = 4 * batch + k;
            if j >= n {
                break;
            }
            for (s, fk) in sums[j / 7].iter_mut().zip(f[k]) {
                *s += w * fk;
            }
        }
    }
    sums
}

/// A region of a patch's parameter domain that splits in four: a flat
/// triangle of normals (split at its edges' midpoints) or a rectangle of
/// a saddle's (ψ, t) (split at its middle).
trait Region: Copy {
    fn quarters(&self) -> [Self; 4];
}

impl Region for [DVec3; 3] {
    fn quarters(&self) -> [Self; 4] {
        let [a, b, c] = *self;
        let (ab, bc, ca) = (0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a));
        [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
    }
}

/// A saddle's parameter rectangle: ψ and t ranges.
type Rect = ([f64; 2], [f64; 2]);

impl Region for Rect {
    fn quarters(&self) -> [Self; 4] {
        let ([p0, p1], [t0, t1]) = *self;
        let (pm, tm) = (0.5 * (p0 + p1), 0.5 * (t0 + t1));
        [
            ([p0, pm], [t0, tm]),
            ([pm, p1], [t0, tm]),
            ([p0, pm], [tm, t1]),
            ([pm, p1], [tm, t1]),
        ]
    }
}

/// What the adaptive cubature needs of a patch: a rule's sums over the
/// first 1 to 4 of four regions (whose points the integrand takes four at
/// a time), a
/// region's size on screen in pixels, its centre's unit normal and its
/// width in normals (radians, about), and the lights' lobes (peak normal,
/// angular width).
struct Cubature<'a, R> {
    rule: &'a dyn Fn(&[R; 4], usize) -> [Sums; 4],
    size_px: &'a dyn Fn(&R) -> f64,
    normals: &'a dyn Fn(&R) -> (DVec3, f64),
    peaks: &'a [(DVec3, f64)],
}

/// Adaptive cubature of a patch from `root`. Each node of the subdivision
/// is summed twice by the rule: whole, and as its four quarters. The
/// quarters are its value, and their gap to the whole is its error
/// estimate (that of the coarser sum, so an overestimate where the rule
/// converges; unlike a gap to a lower-order rule on other points, it
/// cannot vanish where both rules miss a lobe between their points).
/// Nodes are split until their quarters are at most PIECE_PX on screen,
/// and about each light's peak until they are at most PEAK_WIDTHS lobe
/// widths across; then, while the estimates add up to more than
/// CUBATURE_TOLERANCE of the totals (quantities 0–5 together, and 6,
/// the totals kept up to date), the node with the largest share is
/// split; then each node a quarter of which would misplace more than
/// SPLAT_TOLERANCE pixels of the flux. The pieces are the final nodes'
/// quarters and their sums, at most MAX_PIECES.
fn adaptive_cubature<R: Region>(root: R, c: &Cubature<R>) -> Vec<(R, Sums)> {
    let flux = |s: &Sums| s[0] + s[1] + s[2] + s[3] + s[4] + s[5];
    struct Node<R> {
        region: R,
        quarters: [R; 4],
        parts: [Sums; 4],
        sums: Sums,
        flux_gap: f64,
        cover_gap: f64,
    }
    // A node from its region and that region's whole sum.
    let make = |region: R, whole: Sums| {
        let quarters = region.quarters();
        let parts = (c.rule)(&quarters, 4);
        let sums: Sums = std::array::from_fn(|k| parts.iter().map(|p| p[k]).sum());
        Node {
            region,
            quarters,
            parts,
            sums,
            flux_gap: (flux(&sums) - flux(&whole)).abs(),
            cover_gap: (sums[6] - whole[6]).abs(),
        }
    };
    let mut nodes = vec![make(root, (c.rule)(&[root; 4], 1)[0])];
    let mut split = vec![false];
    // Room for one more split: every leaf node holds four pieces.
    let mut leaves = 1usize;
    let room = |leaves: usize| 4 * (leaves + 3) <= MAX_PIECES;
    // Node k split: its quarters become nodes (appended), it is flagged.
    let split_node = |nodes: &mut Vec<Node<R>>, split: &mut Vec<bool>, k: usize| {
        split[k] = true;
        for q in 0..4 {
            let (region, whole) = (nodes[k].quarters[q], nodes[k].parts[q]);
            nodes.push(make(region, whole));
            split.push(false);
        }
    };
    // Splits every node (and its quarters in turn) that `must` holds for.
    let sweep = |nodes: &mut Vec<Node<R>>,
                 split: &mut Vec<bool>,
                 leaves: &mut usize,
                 must: &dyn Fn(&Node<R>) -> bool| {
        let mut k = 0;
        while k < nodes.len() && room(*leaves) {
            if !split[k] && must(&nodes[k]) {
                split_node(nodes, split, k);
                *leaves += 3;
            }
            k += 1;
        }
    };
    sweep(&mut nodes, &mut split, &mut leaves, &|n| {
        (c.size_px)(&n.quarters[0]) > PIECE_PX
    });
    // About each lobe's peak, nodes wider than PEAK_WIDTHS lobe widths: a
    // lobe narrower than a node's rule's point spacing can fall between all
    // its points (and its quarters'), where no estimate sees it.
    sweep(&mut nodes, &mut split, &mut leaves, &|n| {
        let (centre, width) = (c.normals)(&n.region);
        c.peaks.iter().any(|&(peak, lobe)| {
            width > PEAK_WIDTHS * lobe && (centre - peak).length() < width + lobe
        })
    });
    let live: Vec<usize> = (0..nodes.len()).filter(|&k| !split[k]).collect();
    // The totals and the estimates' sums, kept up to date as nodes split
    // (a lobe between the first rule's points makes the first totals far
    // off); the heap orders the nodes by their shares of the first totals.
    let mut total_flux: f64 = live.iter().map(|&k| flux(&nodes[k].sums)).sum();
    let mut total_cover: f64 = live.iter().map(|&k| nodes[k].sums[6]).sum();
    let mut flux_gaps: f64 = live.iter().map(|&k| nodes[k].flux_gap).sum();
    let mut cover_gaps: f64 = live.iter().map(|&k| nodes[k].cover_gap).sum();
    let (order_flux, order_cover) = (total_flux.abs(), total_cover.abs());
    let share = |n: &Node<R>| {
        let of = |gap: f64, total: f64| if total > 0.0 { gap / total } else { 0.0 };
        of(n.flux_gap, order_flux).max(of(n.cover_gap, order_cover))
    };
    // A max-heap of (share, index), ties broken by index.
    let key = |k: usize, n: &Node<R>| (ordered(share(n)), k);
    let mut heap: std::collections::BinaryHeap<(u64, usize)> =
        live.iter().map(|&k| key(k, &nodes[k])).collect();
    let converged = |gaps: f64, total: f64| gaps <= CUBATURE_TOLERANCE * total.abs();
    while !(converged(flux_gaps, total_flux) && converged(cover_gaps, total_cover)) && room(leaves)
    {
        let Some((_, k)) = heap.pop() else {
            break;
        };
        total_flux -= flux(&nodes[k].sums);
        total_cover -= nodes[k].sums[6];
        flux_gaps -= nodes[k].flux_gap;
        cover_gaps -= nodes[k].cover_gap;
        let first = nodes.len();
        split_node(&mut nodes, &mut split, k);
        leaves += 3;
        for (j, n) in nodes.iter().enumerate().skip(first) {
            total_flux += flux(&n.sums);
            total_cover += n.sums[6];
            flux_gaps += n.flux_gap;
            cover_gaps += n.cover_gap;
            heap.push(key(j, n));
        }
    }
    // A piece is splatted as if its flux were spread evenly over it, which
    // misplaces it by up to about its size: split the nodes a quarter of
    // which carries a share of the flux times its size on screen over
    // SPLAT_TOLERANCE pixels.
    sweep(&mut nodes, &mut split, &mut leaves, &|n| {
        (0..4).any(|q| {
            let f = if total_flux > 0.0 {
                (flux(&n.parts[q]) / total_flux).abs()
            } else {
                0.0
            };
            f * (c.size_px)(&n.quarters[q]) > SPLAT_TOLERANCE
        })
    });
    nodes
        .iter()
        .zip(&split)
        .filter(|(_, &s)| !s)
        .flat_map(|(n, _)| n.quarters.into_iter().zip(n.parts))
        .collect()
}

/// A non-negative f64 as a key that orders as the number does.
fn ordered(x: f64) -> u64 {
    x.max(0.0).to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// [`surely_hidden`] skips only patches that would draw nothing. On
    /// a generated assembly with one small edge break (most of whose
    /// corners lie behind its other parts or its own faces) and on the
    /// comparison scenes, every corner that it calls hidden, drawn in full, splats
    /// nothing. Some corners must be called hidden and some drawn, or the
    /// test proves nothing.
    #[test]
    fn corners_called_hidden_draw_nothing() {
        use crate::render::face::tests::scene_annotated_with;
        let dir = tempfile::tempdir().expect("temp dir");
        let assembly = dir.path().join("assembly.glb");
        let spec = crate::parts::SceneSpec::new("assembly", crate::parts::assembly(20_000));
        crate::parts::write_scene(&spec, &assembly).expect("assembly written");
        let edge_break = crate::AnnotateOptions {
            radius: crate::annotate::RadiusSpec::Absolute(0.005),
            ..Default::default()
        };
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/comparison");
        let mut scenes = vec![(assembly, Some(edge_break), 480, 270)];
        for name in [
            "cube_four_lights",
            "box_subpixel",
            "l_bracket_sun",
            "hex_prism",
        ] {
            scenes.push((
                root.join(format!("{name}.glb")),
                Some(Default::default()),
                160,
                120,
            ));
        }
        let (mut hidden, mut drawn, mut total) = (0usize, 0usize, 0usize);
        for (path, options, w, h) in &scenes {
            let (scene, bvh, prepared) = scene_annotated_with(path, *w, *h, options.as_ref());
            let faces = crate::render::face::tests::default_faces(&scene, &bvh, &prepared);
            let occluders = CutAway::new(&scene, &bvh);
            let corners =
                super::super::splat::trims_and_corners(&scene.edges, scene.extent).corners;
            for corner in &corners {
                let (own, last) = (corner.own(), Cell::new(NOT_SEEN));
                let called_hidden = surely_hidden(&scene, &occluders, &faces, corner, &own, &last);
                let material = &prepared[corner.material as usize];
                let splats = draw_corner_in_full(&scene, &occluders, &faces, material, corner);
                assert!(
                    !called_hidden || splats.is_empty(),
                    "{}: the corner at {:?} was called hidden but draws {} splats",
                    path.display(),
                    corner.vertex,
                    splats.len()
                );
                hidden += usize::from(called_hidden);
                drawn += usize::from(!splats.is_empty());
                total += 1;
            }
        }
        eprintln!("{total} corners: {hidden} called hidden, {drawn} drawn");
        assert!(
            hidden > 0 && drawn > 0,
            "{hidden} hidden, {drawn} drawn of {total}"
        );
    }

    /// A one-point integrand taken four points at a time.
    fn four(f: impl Fn(DVec3) -> Sums) -> impl Fn([DVec3; 4]) -> [Sums; 4] {
        move |n| n.map(&f)
    }

    /// A one-point saddle integrand taken four frames at a time.
    fn four2(f: impl Fn(SaddlePoint) -> Sums) -> impl Fn([SaddlePoint; 4]) -> [Sums; 4] {
        move |p| p.map(&f)
    }

    /// GGX's D(N·H) (N·H) at N·H = `cos_h`, 0 behind: over the sphere of
    /// normals it integrates to 1.
    fn projected_ggx(cos_h: f64, alpha: f64) -> f64 {
        if cos_h > 0.0 {
            crate::shade::ggx::distribution(cos_h, alpha) * cos_h
        } else {
            0.0
        }
    }

    fn totals<R>(leaves: &[(R, Sums)]) -> Sums {
        let mut t = [0.0; 7];
        for (_, s) in leaves {
            for (a, b) in t.iter_mut().zip(s) {
                *a += b;
            }
        }
        t
    }

    /// Solid angle and ∫ N·V dΩ of spherical triangles against their closed
    /// forms: Van Oosterom and Strackee's tan(Ω/2) = |a·(b×c)| /
    /// (1 + a·b + b·c + c·a), and Lambert's ∫ N dΩ = ½ Σ θ_ij û_ij over the
    /// edges, θ_ij the arc and û_ij the inward unit normal of its great
    /// circle (the polygon formula of irradiance). Measured within 6.2e-9,
    /// held to 1e-5 (the fillet's φ-integral's bound).
    #[test]
    fn solid_angle_and_projected_area_match_closed_forms() {
        let v = DVec3::new(0.3, 0.5, 0.8).normalize();
        for corners in [
            [DVec3::X, DVec3::Y, DVec3::Z],
            [
                DVec3::new(1.0, 0.2, 0.1).normalize(),
                DVec3::new(-0.3, 1.0, 0.4).normalize(),
                DVec3::new(0.1, 0.2, 1.0).normalize(),
            ],
        ] {
            let leaves = integrate_over_normals(
                corners,
                &four(|n: DVec3| [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, n.dot(v)]),
                1.0,
                &[],
            );
            let t = totals(&leaves);
            let [a, b, c] = corners;
            let omega =
                2.0 * (a.dot(b.cross(c)).abs() / (1.0 + a.dot(b) + b.dot(c) + c.dot(a))).atan();
            let inward = a.dot(b.cross(c)).signum();
            let vector: DVec3 = [(a, b), (b, c), (c, a)]
                .iter()
                .map(|&(p, q)| {
                    0.5 * p.dot(q).clamp(-1.0, 1.0).acos() * inward * p.cross(q).normalize()
                })
                .sum();
            let (e0, e6) = (t[0] / omega - 1.0, t[6] / vector.dot(v) - 1.0);
            eprintln!(
                "solid angle {e0:+.2e}, ∫N·V {e6:+.2e} ({} pieces)",
                leaves.len()
            );
            assert!(e0.abs() < 1e-5, "solid angle {} vs {omega}", t[0]);
            assert!(e6.abs() < 1e-5, "∫N·V {} vs {}", t[6], vector.dot(v));
        }
    }

    /// A sharp GGX lobe peaked at a shared corner of four triangles that
    /// tile the hemisphere about its axis: ∫ D(N·H)(N·H) dΩ = 1 (the
    /// distribution's normalisation). Measured within 1.5e-6 at α 0.02,
    /// 0.09 and 0.5; held to 1e-5.
    #[test]
    fn ggx_lobe_at_a_corner_integrates_to_one() {
        let h = DVec3::new(0.2, -0.3, 1.0).normalize();
        let (t1, t2) = h.any_orthonormal_pair();
        for alpha in [0.02, 0.09, 0.5] {
            let lobe = |n: DVec3| [projected_ggx(n.dot(h), alpha), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            let rim = [t1, t2, -t1, -t2];
            let mut total = 0.0;
            for k in 0..4 {
                total += totals(&integrate_over_normals(
                    [rim[k], rim[(k + 1) % 4], h],
                    &four(lobe),
                    1.0,
                    &[(h, alpha)],
                ))[0];
            }
            eprintln!("α {alpha}: ∫ D (N·H) dΩ − 1 = {:+.2e}", total - 1.0);
            assert!((total - 1.0).abs() < 1e-5, "α {alpha}: {total}");
        }
    }

    /// A GGX lobe anywhere in a spherical triangle: the sphere's eight
    /// octants, with the half vector at an octant's centre (where a lobe
    /// narrower than the first rule's spacing falls between its points),
    /// at a general point, near an edge and near a corner. ∫ D(N·H)(N·H) dΩ
    /// = 1 and ∫ max(N·V, 0) dΩ = π over the sphere. Measured within
    /// 4.9e-5 (α 0.02), 2.3e-5 (α 0.09) and 2.3e-5 (α 0.3); held to 1e-4,
    /// the corner sprites' bound (CUBATURE_TOLERANCE). The cubature this
    /// replaced (error indicated by a degree-2 rule on the edge midpoints)
    /// was off by 1.2e-2 with a lobe of α 0.02 at the octant's centre, and
    /// without the splits about the peak the near-corner lobe is off by
    /// 8e-4.
    #[test]
    fn ggx_lobe_anywhere_in_an_octant_integrates_to_one() {
        let v = DVec3::new(-0.2, 0.4, 0.9).normalize();
        for alpha in [0.02, 0.09, 0.3] {
            for h in [
                DVec3::ONE,
                DVec3::new(0.3, 0.5, 0.8),
                DVec3::new(0.71, 0.71, 0.06),
                DVec3::new(0.96, 0.16, 0.21),
            ] {
                let h = h.normalize();
                let lobe = |n: DVec3| {
                    let d = projected_ggx(n.dot(h), alpha);
                    [d, 0.0, 0.0, 0.0, 0.0, 0.0, n.dot(v).max(0.0)]
                };
                let (mut lobe_total, mut cover_total) = (0.0, 0.0);
                for octant in 0..8 {
                    let sign = |bit: usize| if octant & (1 << bit) != 0 { -1.0 } else { 1.0 };
                    let corners = [DVec3::X * sign(0), DVec3::Y * sign(1), DVec3::Z * sign(2)];
                    let t = totals(&integrate_over_normals(
                        corners,
                        &four(lobe),
                        0.1,
                        &[(h, alpha)],
                    ));
                    lobe_total += t[0];
                    cover_total += t[6];
                }
                let (e_lobe, e_cover) = (lobe_total - 1.0, cover_total / PI - 1.0);
                eprintln!("α {alpha} H {h:.2}: ∫ D (N·H) dΩ − 1 = {e_lobe:+.2e}, ∫ N·V dΩ / π − 1 = {e_cover:+.2e}");
                assert!(e_lobe.abs() < 1e-4, "α {alpha}, H {h}: {lobe_total}");
                assert!(e_cover.abs() < 1e-4, "α {alpha}, H {h}: {cover_total}");
            }
        }
    }

    /// The saddle's cubature ([`saddle_cubature`]) against closed forms:
    /// the torus quarter's area r² θ (π − 1) (∫∫ (2 − cos t) dψ dt over
    /// [0, θ] × [0, π/2]), and a GGX lobe over the whole sphere of the
    /// parametrisation's normals (ψ all round, t from −π/2 to π/2, dΩ =
    /// cos t dψ dt), ∫ D(N·H)(N·H) dΩ = 1, with H at the equator, at a
    /// general point and near the pole, where the cells narrow to points.
    /// Measured within 1e-13 (area) and 5.9e-5 (lobes); held to 1e-4, the
    /// corner sprites' bound.
    #[test]
    fn saddle_cubature_matches_closed_forms() {
        use std::f64::consts::{FRAC_PI_2, TAU};
        let saddle = Saddle {
            axis: DVec3::ZERO,
            up: DVec3::Z,
            start: DVec3::X,
            across: DVec3::Y,
            sweep: 1.3,
            radius: 0.5,
            sign: -1.0,
        };
        let area = |(_, _, da): SaddlePoint| [da, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let cells = saddle_cubature(
            &saddle,
            ([0.0, 1.3], [0.0, FRAC_PI_2]),
            &four2(area),
            1.0,
            &[],
        );
        let expected = 0.25 * 1.3 * (PI - 1.0);
        let e_area = totals(&cells)[0] / expected - 1.0;
        eprintln!("saddle area − 1 = {e_area:+.2e}");
        assert!(e_area.abs() < 1e-4, "area {}", totals(&cells)[0]);
        for alpha in [0.02, 0.09, 0.3] {
            for h in [
                DVec3::new(0.6, 0.8, 0.0),
                DVec3::new(-0.3, 0.5, 0.8),
                DVec3::new(0.05, 0.02, 1.0),
            ] {
                let h = h.normalize();
                // cos t ≥ 0 for t in [−π/2, π/2]: the length of N across F.
                let lobe = |(_, n, _): SaddlePoint| {
                    let cos_t = (n - n.dot(saddle.up) * saddle.up).length();
                    let d = projected_ggx(n.dot(h), alpha) * cos_t;
                    [d, 0.0, 0.0, 0.0, 0.0, 0.0, cos_t]
                };
                let root = ([0.0, TAU], [-FRAC_PI_2, FRAC_PI_2]);
                let t = totals(&saddle_cubature(
                    &saddle,
                    root,
                    &four2(lobe),
                    0.1,
                    &[(h, alpha)],
                ));
                let (e_lobe, e_sphere) = (t[0] - 1.0, t[6] / (4.0 * PI) - 1.0);
                eprintln!("saddle α {alpha} H {h:.2}: lobe − 1 = {e_lobe:+.2e}, sphere − 1 = {e_sphere:+.2e}");
                assert!(e_lobe.abs() < 1e-4, "α {alpha}, H {h}: {}", t[0]);
                assert!(e_sphere.abs() < 1e-4, "α {alpha}, H {h}: {}", t[6]);
            }
        }
    }

    /// Radon's square rule integrates every monomial x^a y^b of degree 5
    /// or less over [0, 1]² exactly (1/((a + 1)(b + 1))), and not x⁶.
    #[test]
    fn square_rule_has_degree_five() {
        let rule = square_rule();
        let integral = |a: i32, b: i32| -> f64 {
            rule.iter()
                .map(|&(x, y, w)| w * x.powi(a) * y.powi(b))
                .sum()
        };
        for a in 0..=5 {
            for b in 0..=5 - a {
                let exact = 1.0 / ((a + 1) * (b + 1)) as f64;
                assert!((integral(a, b) - exact).abs() < 1e-14, "x^{a} y^{b}");
            }
        }
        assert!((integral(6, 0) - 1.0 / 7.0).abs() > 1e-6);
    }

    /// A corner patch of a material that varies over the surface takes
    /// the mean of its three faces' at the corner's vertex: on the
    /// vertex-coloured cube, the metal's F0 (its base colour) is the mean
    /// of the three faces' stored colours there, and its emission that of
    /// an emissive factor.
    #[test]
    fn a_varying_corner_takes_its_faces_at_its_vertex() {
        use crate::render::face::tests::scene_annotated_with;
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let path = root.join("fixtures/comparison/coloured_metal.glb");
        let (scene, _, prepared) = scene_annotated_with(&path, 160, 120, Some(&Default::default()));
        let corners = super::super::splat::trims_and_corners(&scene.edges, scene.extent).corners;
        assert!(!corners.is_empty());
        for corner in &corners {
            let (material, emission) = corner_material(&scene, &prepared, corner);
            assert_eq!(emission, [0.0; 3]);
            let mut mean = [0.0f64; 3];
            for &tri in &corner.tris {
                let at = scene.triangles[tri as usize]
                    .into_iter()
                    .find(|&i| {
                        scene.positions[i as usize]
                            .as_dvec3()
                            .distance(corner.vertex)
                            < 1e-9
                    })
                    .expect("the face has the corner's vertex");
                for (k, m) in mean.iter_mut().enumerate() {
                    *m += scene.colours[at as usize][k] as f64 / 3.0;
                }
            }
            for k in 0..3 {
                assert!(
                    (material.f0_metal[k] - mean[k]).abs() < 1e-6,
                    "corner at {:?}: F0 {:?}, faces' mean {mean:?}",
                    corner.vertex,
                    material.f0_metal
                );
            }
        }
    }
}
