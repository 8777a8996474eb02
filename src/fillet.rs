//! Stage 4, fillets: give each feature edge a radius and make sure it fits.
//!
//! A fillet of radius r on an edge of turning angle θ touches each adjacent
//! face at the tangent offset t = r·tan(θ/2) from the sharp edge
//! (a circle tangent to two lines at angle θ). It fits when each face extends at least that far. We
//! measure how far by walking across the face region from the edge's
//! midpoint, perpendicular to the edge, along the surface (through smooth
//! edges, unfolding the direction across each), until a feature edge or a
//! boundary is met. Another fillet starts at a feature edge, so each may use
//! half the distance; at a boundary the whole of it.

use glam::DVec3;

use crate::edges::{FeatureEdge, Topology, NONE};

/// Result of fitting one fillet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    pub radius: f64,
    pub clamped: bool,
}

/// Most triangles one walk may cross before giving up (the face is then
/// taken as wide enough).
const MAX_STEPS: usize = 4096;

/// How far the face region extends from point `start` on side `slot` of
/// triangle `face`, walking in direction `dir` (in the triangle's plane,
/// pointing into it), up to `enough`. Returns `(distance, at_feature)`:
/// `at_feature` is true when the walk ended on a feature edge, false at a
/// boundary; `None` when the region reaches `enough` or the walk gives up.
fn walk_region(
    topo: &Topology,
    face: u32,
    slot: usize,
    start: DVec3,
    dir: DVec3,
    enough: f64,
) -> Option<(f64, bool)> {
    let mut face = face as usize;
    let mut entry = slot;
    let mut point = start;
    let mut dir = dir.normalize();
    let mut travelled = 0.0;
    for _ in 0..MAX_STEPS {
        let t = topo.triangles[face];
        let n = topo.normals[face];
        let corner = |i: usize| topo.positions[t[i % 3] as usize].as_dvec3();
        // Exit through one of the other two sides: solve point + s·dir =
        // a + u·(b − a) in the triangle's plane, with s > 0 and u in [0, 1].
        let mut best: Option<(f64, usize)> = None;
        for side in 0..3 {
            if side == entry {
                continue;
            }
            let (a, b) = (corner(side), corner(side + 1));
            let e = b - a;
            let denom = dir.cross(e).dot(n);
            if denom.abs() < 1e-300 {
                continue;
            }
            let s = (a - point).cross(e).dot(n) / denom;
            let u = (a - point).cross(dir).dot(n) / denom;
            if s > 1e-12 * (1.0 + travelled)
                && (-1e-9..=1.0 + 1e-9).contains(&u)
                && best.is_none_or(|(bs, _)| s < bs)
            {
                best = Some((s, side));
            }
        }
        let (s, side) = best?;
        travelled += s;
        if travelled >= enough {
            return None;
        }
        point += s * dir;
        if topo.is_feature[face][side] {
            return Some((travelled, true));
        }
        let next = topo.neighbours[face][side];
        if next == NONE {
            return Some((travelled, false));
        }
        let next = next as usize;
        // Unfold the direction across the shared side: keep its component
        // along the side, turn the perpendicular part into the next plane.
        let (a, b) = (corner(side), corner(side + 1));
        let along = (b - a).normalize();
        let a_part = dir.dot(along);
        let nn = topo.normals[next];
        let mut across = nn.cross(along);
        let tn = topo.triangles[next];
        let next_slot = (0..3)
            .find(|&k| {
                let (x, y) = (tn[k], tn[(k + 1) % 3]);
                (x == t[side] && y == t[(side + 1) % 3]) || (y == t[side] && x == t[(side + 1) % 3])
            })
            .unwrap_or(0);
        let far = topo.positions[tn[(next_slot + 2) % 3] as usize].as_dvec3();
        if across.dot(far - point) < 0.0 {
            across = -across;
        }
        let perp = (1.0 - a_part * a_part).max(0.0).sqrt();
        dir = (a_part * along + perp * across).normalize();
        face = next;
        entry = next_slot;
    }
    None
}

/// Fit a fillet of `requested` radius to `edge`: clamp it so that its
/// tangent offset r·tan(θ/2) fits on both faces.
pub fn fit(topo: &Topology, edge: &FeatureEdge, requested: f64) -> Fit {
    let half_tan = (edge.angle / 2.0).tan();
    if requested <= 0.0 || half_tan <= 0.0 {
        return Fit {
            radius: requested.max(0.0),
            clamped: false,
        };
    }
    let offset = requested * half_tan;
    let p0 = topo.positions[edge.vertices[0] as usize].as_dvec3();
    let p1 = topo.positions[edge.vertices[1] as usize].as_dvec3();
    let mid = 0.5 * (p0 + p1);
    let tangent = (p1 - p0).normalize();
    let mut allowed = f64::INFINITY;
    for side in 0..2 {
        let face = edge.faces[side] as usize;
        let slot = edge.slots[side] as usize;
        let n = topo.normals[face];
        let t = topo.triangles[face];
        let far = topo.positions[t[(slot + 2) % 3] as usize].as_dvec3();
        let mut dir = n.cross(tangent);
        if dir.dot(far - mid) < 0.0 {
            dir = -dir;
        }
        // Only distances below 2·offset can clamp; stop walking beyond that.
        if let Some((distance, at_feature)) =
            walk_region(topo, face as u32, slot, mid, dir, 2.0 * offset)
        {
            let room = if at_feature { distance / 2.0 } else { distance };
            allowed = allowed.min(room);
        }
    }
    if offset > allowed {
        Fit {
            radius: allowed / half_tan,
            clamped: true,
        }
    } else {
        Fit {
            radius: requested,
            clamped: false,
        }
    }
}
