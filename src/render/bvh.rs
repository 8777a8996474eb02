//! A bounding-volume hierarchy over the scene's triangles, for shadow rays
//! (any-hit queries). Built by splitting at the object median along the
//! longest axis of the centroids' bounds, down to leaves of at most four
//! triangles; the structure depends only on the input, so renders are
//! repeatable whatever the thread count.

use glam::{DVec3, Vec3};

const LEAF_SIZE: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Leaf: first index into `order`; inner: index of the left child (the
    /// right child follows the left subtree).
    start: u32,
    /// Triangles in a leaf; 0 for an inner node, whose right child is `right`.
    count: u32,
    right: u32,
}

/// The hierarchy, with its own copy of the triangles' corners.
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    /// Per triangle (in `order`): corner a, edge b − a, edge c − a.
    corners: Vec<[Vec3; 3]>,
}

impl Bvh {
    /// Build over `triangles` indexing `positions`.
    pub fn build(positions: &[Vec3], triangles: &[[u32; 3]]) -> Bvh {
        let n = triangles.len();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let tri = |i: u32| triangles[i as usize].map(|v| positions[v as usize]);
        let centroids: Vec<Vec3> = (0..n as u32)
            .map(|i| {
                let [a, b, c] = tri(i);
                (a + b + c) / 3.0
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
        // Explicit stack of (node index, range) to fill.
        nodes.push(Node {
            lo: Vec3::ZERO,
            hi: Vec3::ZERO,
            start: 0,
            count: 0,
            right: 0,
        });
        let mut stack = vec![(0usize, 0usize, n)];
        while let Some((node, start, end)) = stack.pop() {
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            let (mut clo, mut chi) = (lo, hi);
            for &i in &order[start..end] {
                for p in tri(i) {
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
                clo = clo.min(centroids[i as usize]);
                chi = chi.max(centroids[i as usize]);
            }
            nodes[node].lo = lo;
            nodes[node].hi = hi;
            let extent = chi - clo;
            if end - start <= LEAF_SIZE || extent.max_element() <= 0.0 {
                nodes[node].start = start as u32;
                nodes[node].count = (end - start) as u32;
                continue;
            }
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            let mid = start + (end - start) / 2;
            order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
                centroids[a as usize][axis]
                    .total_cmp(&centroids[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let left = nodes.len();
            nodes.push(nodes[node]);
            let right = nodes.len();
            nodes.push(nodes[node]);
            nodes[node].start = left as u32;
            nodes[node].right = right as u32;
            nodes[node].count = 0;
            stack.push((right, mid, end));
            stack.push((left, start, mid));
        }
        let corners = order
            .iter()
            .map(|&i| {
                let [a, b, c] = tri(i);
                [a, b - a, c - a]
            })
            .collect();
        Bvh {
            nodes,
            order,
            corners,
        }
    }

    /// Whether the segment from `origin` along unit `dir` up to distance
    /// `t_max` hits any triangle other than those in `ignore`.
    pub fn occluded(&self, origin: DVec3, dir: DVec3, t_max: f64, ignore: &[u32]) -> bool {
        let o = origin.as_vec3();
        let d = dir.as_vec3();
        let inv = Vec3::ONE / d;
        let t_max = t_max.min(f32::MAX as f64) as f32;
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            // Slab test.
            let t0 = (node.lo - o) * inv;
            let t1 = (node.hi - o) * inv;
            let near = t0.min(t1).max_element().max(0.0);
            let far = t0.max(t1).min_element().min(t_max);
            if near > far * (1.0 + 4.0 * f32::EPSILON) {
                continue;
            }
            if node.count > 0 {
                for k in node.start..node.start + node.count {
                    let id = self.order[k as usize];
                    if ignore.contains(&id) {
                        continue;
                    }
                    if hit(&self.corners[k as usize], o, d, t_max) {
                        return true;
                    }
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.start;
                stack[top + 1] = node.right;
                top += 2;
            }
        }
        false
    }
}

/// Möller–Trumbore: does the ray hit the triangle at 0 < t < t_max?
fn hit(tri: &[Vec3; 3], o: Vec3, d: Vec3, t_max: f32) -> bool {
    let [a, e1, e2] = *tri;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(q) * inv;
    t > 0.0 && t < t_max
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_blocker_and_respects_ignore_and_range() {
        // A grid of small triangles in the plane z = 1.
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let base = positions.len() as u32;
                let (x, y) = (i as f32 * 0.1, j as f32 * 0.1);
                positions.push(Vec3::new(x, y, 1.0));
                positions.push(Vec3::new(x + 0.1, y, 1.0));
                positions.push(Vec3::new(x, y + 0.1, 1.0));
                triangles.push([base, base + 1, base + 2]);
            }
        }
        let bvh = Bvh::build(&positions, &triangles);
        let up = DVec3::Z;
        // Through the lower-left half of cell (3, 4).
        let o = DVec3::new(0.32, 0.42, 0.0);
        assert!(bvh.occluded(o, up, 10.0, &[]));
        assert!(
            !bvh.occluded(o, up, 0.5, &[]),
            "the blocker is beyond t_max"
        );
        assert!(!bvh.occluded(o, -up, 10.0, &[]), "behind the origin");
        assert!(!bvh.occluded(o, up, 10.0, &[3 * 20 + 4]), "ignored");
        // Upper-right half of a cell is empty.
        assert!(!bvh.occluded(DVec3::new(0.38, 0.48, 0.0), up, 10.0, &[]));
    }
}
