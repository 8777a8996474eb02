//! Stage 2, weld: merge vertices that share a position (within a tolerance)
//! across all primitives of a mesh.
//!
//! CAD exports and Blender's glTF exporter split vertices at every normal
//! seam, so without welding no edge would have two faces.

use glam::{DVec3, Vec3};
use rustc_hash::FxHashMap;

/// Default weld tolerance, as a fraction of the mesh's bounding-box diagonal.
pub const DEFAULT_RELATIVE_TOLERANCE: f64 = 1e-5;

/// Result of welding: each input vertex's welded id, and the welded
/// positions (the first input vertex of each cluster is its representative).
#[derive(Clone, Debug, Default)]
pub struct Welded {
    pub remap: Vec<u32>,
    pub positions: Vec<Vec3>,
}

/// Axis-aligned bounding box of `points`; `None` when empty.
pub fn bounds(points: &[Vec3]) -> Option<(Vec3, Vec3)> {
    let first = *points.first()?;
    Some(
        points
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
    )
}

/// Weld `positions`: vertex j joins the earliest representative within
/// Euclidean distance `tolerance` (mesh units), else becomes one itself.
///
/// Uses a uniform grid of cell size 2·tolerance, so each query looks at the
/// cells overlapping the cube [p − tol, p + tol]: at most 8, usually 1.
/// A tolerance of 0 welds only bit-identical positions (with +0 = −0).
/// The result is deterministic: it depends only on the input order.
pub fn weld(positions: &[Vec3], tolerance: f64) -> Welded {
    // Bit-identical copies first, one hash lookup each: the split vertices
    // of CAD and Blender exports are exact copies, so this pass does most of
    // the work and the tolerance pass only sees distinct positions. The
    // result is the same as welding the input directly, since copies find
    // the same earliest representative.
    let mut exact: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    exact.reserve(positions.len() / 4);
    let mut distinct: Vec<Vec3> = Vec::new();
    let to_distinct: Vec<u32> = positions
        .iter()
        .map(|&p| {
            // Adding 0.0 turns −0 into +0 so both weld together.
            let key = (p + Vec3::ZERO).to_array().map(f32::to_bits);
            *exact.entry(key).or_insert_with(|| {
                distinct.push(p);
                distinct.len() as u32 - 1
            })
        })
        .collect();
    drop(exact);
    if tolerance <= 0.0 {
        return Welded {
            remap: to_distinct,
            positions: distinct,
        };
    }
    let clusters = weld_within(&distinct, tolerance);
    Welded {
        remap: to_distinct
            .iter()
            .map(|&d| clusters.remap[d as usize])
            .collect(),
        positions: clusters.positions,
    }
}

/// The tolerance pass of [`weld`] over distinct positions.
fn weld_within(positions: &[Vec3], tolerance: f64) -> Welded {
    let mut remap = Vec::with_capacity(positions.len());
    let mut welded: Vec<Vec3> = Vec::new();
    let cell = 2.0 * tolerance;
    let tol2 = tolerance * tolerance;
    let cell_of = |x: f64| (x / cell).floor() as i64;
    // Grid cell -> head of a chain of representatives in `next`.
    let mut heads: FxHashMap<[i64; 3], u32> = FxHashMap::default();
    heads.reserve(positions.len());
    let mut next: Vec<u32> = Vec::new();
    const END: u32 = u32::MAX;
    for &p in positions {
        let q = p.as_dvec3();
        let lo = (q - DVec3::splat(tolerance)).to_array().map(cell_of);
        let hi = (q + DVec3::splat(tolerance)).to_array().map(cell_of);
        let mut best = END;
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let mut at = heads.get(&[x, y, z]).copied().unwrap_or(END);
                    while at != END {
                        if at < best && welded[at as usize].as_dvec3().distance_squared(q) <= tol2 {
                            best = at;
                        }
                        at = next[at as usize];
                    }
                }
            }
        }
        if best == END {
            best = welded.len() as u32;
            welded.push(p);
            let key = q.to_array().map(cell_of);
            let head = heads.entry(key).or_insert(END);
            next.push(*head);
            *head = best;
        }
        remap.push(best);
    }
    Welded {
        remap,
        positions: welded,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welds_within_tolerance_only() {
        let p = [
            Vec3::ZERO,
            Vec3::new(1e-7, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 2e-6, 0.0),
            Vec3::new(-0.0, 0.0, 0.0),
        ];
        let w = weld(&p, 1e-6);
        assert_eq!(w.remap, vec![0, 0, 1, 2, 0]);
        assert_eq!(w.positions.len(), 3);
        let exact = weld(&p, 0.0);
        assert_eq!(exact.remap, vec![0, 1, 2, 3, 0]);
    }

    #[test]
    fn neighbours_across_cell_borders_are_found() {
        // Straddle a cell border at x = 0 (cell size 2e-3).
        let p = [Vec3::new(-4e-4, 0.0, 0.0), Vec3::new(4e-4, 0.0, 0.0)];
        let w = weld(&p, 1e-3);
        assert_eq!(w.remap, vec![0, 0]);
    }
}
