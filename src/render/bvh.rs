//! A bounding-volume hierarchy over the scene's triangles, for shadow rays
//! (any-hit queries). Built top-down with the surface area heuristic over
//! SAH_BINS bins of the centroids along the longest axis (cost of a split:
//! A_left·N_left + A_right·N_right, MacDonald and Booth 1990), falling back
//! to the object median when no split beats a leaf, down to leaves of at
//! most four triangles. The structure depends only on the input, so renders
//! are repeatable whatever the thread count.

use glam::{DVec3, Vec3};

const LEAF_SIZE: usize = 4;
/// Candidate split planes per node: SAH_BINS − 1 between equal bins.
const SAH_BINS: usize = 16;
/// Deepest the surface area heuristic builds; below it the build splits at
/// the median, which halves the count at every level, so no leaf lies
/// deeper than MAX_DEPTH + 32 (u32 triangle indices).
const MAX_DEPTH: usize = 48;
/// Nodes a traversal keeps waiting in place (each level of the four-wide
/// tree leaves at most three siblings waiting, so this is about 21
/// levels); deeper ones spill to the heap. A fixed array for the deepest
/// possible tree, 3 (MAX_DEPTH + 32) + 1 nodes, would be zeroed (1 KB) for
/// every shadow ray.
const STACK_INLINE: usize = 64;

/// The traversal's stack of node indices: [`STACK_INLINE`] in place, the
/// rest (never, for any tree built here so far) in a vector.
struct TraversalStack {
    inline: [u32; STACK_INLINE],
    top: usize,
    spill: Vec<u32>,
}

impl TraversalStack {
    fn with_root() -> TraversalStack {
        TraversalStack {
            inline: [0; STACK_INLINE],
            top: 1,
            spill: Vec::new(),
        }
    }

    #[inline]
    fn push(&mut self, node: u32) {
        if self.top < STACK_INLINE {
            self.inline[self.top] = node;
            self.top += 1;
        } else {
            self.spill.push(node);
        }
    }

    /// The node pushed last (the spill holds the newest when it holds any).
    #[inline]
    fn pop(&mut self) -> Option<u32> {
        if let Some(node) = self.spill.pop() {
            return Some(node);
        }
        if self.top == 0 {
            return None;
        }
        self.top -= 1;
        Some(self.inline[self.top])
    }
}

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
    /// The binary hierarchy collapsed to four children per node.
    nodes: Vec<Node4>,
    order: Vec<u32>,
    /// Per triangle (in `order`): corner a, edge b − a, edge c − a.
    corners: Vec<[Vec3; 3]>,
}

impl Bvh {
    /// Build over `triangles` indexing `positions`.
    pub fn build(positions: &[Vec3], triangles: &[[u32; 3]]) -> Bvh {
        use rayon::prelude::*;
        let n = triangles.len();
        let tri = |i: usize| triangles[i].map(|v| positions[v as usize]);
        // Per triangle its box and centroid, once: the build reads them
        // at every level.
        let boxes: Vec<(Vec3, Vec3)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let [a, b, c] = tri(i);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        let centroids: Vec<Vec3> = (0..n)
            .into_par_iter()
            .map(|i| {
                let [a, b, c] = tri(i);
                (a + b + c) / 3.0
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut scratch = vec![0u32; n];
        let input = BuildInput {
            boxes: &boxes,
            centroids: &centroids,
        };
        let all = Bounds::of(&input, &order);
        let (root, below) = build_subtree(&input, &mut order, &mut scratch, 0, 0, all);
        // The binary tree in the order a depth-first build allocates it:
        // the root, then every split's pair of children followed by the
        // left child's descendants and the right child's.
        let mut nodes = Vec::with_capacity(1 + below.len());
        nodes.push(root.shifted(1));
        nodes.extend(below.iter().map(|node| node.shifted(1)));
        let corners = order
            .par_iter()
            .map(|&i| {
                let [a, b, c] = tri(i as usize);
                [a, b - a, c - a]
            })
            .collect();
        Bvh {
            nodes: if n == 0 { Vec::new() } else { collapse(&nodes) },
            order,
            corners,
        }
    }

    /// Whether the segment from `origin` along unit `dir` up to distance
    /// `t_max` hits any triangle other than those in `ignore`.
    pub fn occluded(&self, origin: DVec3, dir: DVec3, t_max: f64, ignore: &[u32]) -> bool {
        let mut none = Occluder::NONE;
        self.occluded_remembering(origin, dir, t_max, ignore, &mut none)
    }

    /// [`Bvh::occluded`] where a hit counts only if `counts(triangle, t)`
    /// says so (t the hit's distance along `dir`): the traversal goes on
    /// past the hits it rejects, so a ray is blocked by the first hit that
    /// counts. The edge pass rejects hits in the strips that a filleted
    /// edge cuts away, where the ray misses the fillet itself.
    pub fn occluded_where(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        ignore: &[u32],
        counts: &dyn Fn(u32, f64) -> bool,
    ) -> bool {
        let (o, d) = (origin.as_vec3(), dir.as_vec3());
        let t_max = t_max.min(f32::MAX as f64) as f32;
        self.any_leaf_triangle(o, d, t_max, |k| {
            let tri = self.order[k];
            !ignore.contains(&tri)
                && hit_at(&self.corners[k], o, d, t_max).is_some_and(|t| counts(tri, t as f64))
        })
    }

    /// [`Bvh::occluded`], trying first the triangle that blocked the last
    /// ray given the same `last` (a shadow cache, Haines and Greenberg
    /// 1986: neighbouring shadow rays to one light are mostly blocked by
    /// the same triangle). The answer is the same with any `last`; only
    /// the work differs. A blocking triangle found is stored in `last`.
    pub fn occluded_remembering(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_max: f64,
        ignore: &[u32],
        last: &mut Occluder,
    ) -> bool {
        let o = origin.as_vec3();
        let d = dir.as_vec3();
        let t_max = t_max.min(f32::MAX as f64) as f32;
        let k = last.0 as usize;
        if k < self.corners.len()
            && !ignore.contains(&self.order[k])
            && hit(&self.corners[k], o, d, t_max)
        {
            return true;
        }
        self.any_leaf_triangle(o, d, t_max, |k| {
            if ignore.contains(&self.order[k]) || !hit(&self.corners[k], o, d, t_max) {
                return false;
            }
            *last = Occluder(k as u32);
            true
        })
    }

    /// Whether `take(k)` accepts some triangle (k its index in `order` and
    /// `corners`) in a leaf whose box the ray from `o` along `d` enters
    /// before `t_max`: the any-hit traversal, stopping at the first.
    #[inline(always)]
    fn any_leaf_triangle(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        mut take: impl FnMut(usize) -> bool,
    ) -> bool {
        // Clamped to finite values, so that the slab tests never meet
        // 0 × ∞ (a ray along a slab's plane from on it): NaN-free, they
        // can take the plain one-instruction min and max.
        let inv = (Vec3::ONE / d).clamp(Vec3::splat(-MAX_INVERSE), Vec3::splat(MAX_INVERSE));
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = TraversalStack::with_root();
        while let Some(index) = stack.pop() {
            let node = &self.nodes[index as usize];
            // Slab tests of the four children at once (lanes a compiler
            // can vectorise).
            let mut enters = [false; 4];
            for (lane, enter) in enters.iter_mut().enumerate() {
                let (tx0, tx1) = (
                    (node.lo[0][lane] - o.x) * inv.x,
                    (node.hi[0][lane] - o.x) * inv.x,
                );
                let (ty0, ty1) = (
                    (node.lo[1][lane] - o.y) * inv.y,
                    (node.hi[1][lane] - o.y) * inv.y,
                );
                let (tz0, tz1) = (
                    (node.lo[2][lane] - o.z) * inv.z,
                    (node.hi[2][lane] - o.z) * inv.z,
                );
                let (lo, hi) = (min(tx0, tx1), max(tx0, tx1));
                let near = max(max(max(lo, min(ty0, ty1)), min(tz0, tz1)), 0.0);
                let far = min(min(min(hi, max(ty0, ty1)), max(tz0, tz1)), t_max);
                *enter = near <= far * (1.0 + 4.0 * f32::EPSILON);
            }
            for lane in 0..4 {
                if !enters[lane] {
                    continue;
                }
                let (child, count) = (node.child[lane], node.count[lane]);
                if child == NO_CHILD {
                    continue;
                }
                if count == 0 {
                    stack.push(child);
                    continue;
                }
                for k in child..child + count {
                    if take(k as usize) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// The largest reciprocal direction component a slab test uses (a
/// direction component under 1e-30 counts as parallel to the slab: with
/// coordinates differing by at least a float32 step of the scene, the
/// slab's t then lies beyond any other's).
const MAX_INVERSE: f32 = 1e30;

/// The smaller of two NaN-free floats (`f32::min` also orders NaN, which
/// costs more instructions in the slab tests).
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The larger of two NaN-free floats.
#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// What the build reads of every triangle: its box and its centroid.
struct BuildInput<'a> {
    boxes: &'a [(Vec3, Vec3)],
    centroids: &'a [Vec3],
}

/// The box of some triangles and the box of their centroids.
#[derive(Clone, Copy)]
struct Bounds {
    lo: Vec3,
    hi: Vec3,
    clo: Vec3,
    chi: Vec3,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        lo: Vec3::splat(f32::INFINITY),
        hi: Vec3::splat(f32::NEG_INFINITY),
        clo: Vec3::splat(f32::INFINITY),
        chi: Vec3::splat(f32::NEG_INFINITY),
    };

    #[inline]
    fn add(&mut self, input: &BuildInput, i: u32) {
        let (blo, bhi) = input.boxes[i as usize];
        let c = input.centroids[i as usize];
        self.lo = self.lo.min(blo);
        self.hi = self.hi.max(bhi);
        self.clo = self.clo.min(c);
        self.chi = self.chi.max(c);
    }

    fn of(input: &BuildInput, ids: &[u32]) -> Bounds {
        let mut b = Bounds::EMPTY;
        for &i in ids {
            b.add(input, i);
        }
        b
    }
}

/// Subtrees of more triangles than this are built on two threads.
const PARALLEL_BUILD: usize = 4096;

impl Node {
    /// This node with its child indices moved by `offset` (inner nodes
    /// only: a leaf's `start` indexes triangles).
    fn shifted(mut self, offset: usize) -> Node {
        if self.count == 0 {
            self.start += offset as u32;
            self.right += offset as u32;
        }
        self
    }
}

/// The subtree over `ids` (= order[start..start + ids.len()]), reordering
/// `ids`: its root, with child indices relative to the start of the
/// returned list, and the nodes below the root in depth-first allocation
/// order (the children pair, the left child's descendants, the right
/// child's). `bounds` are those of `ids`, found by the parent as it
/// partitioned them. Top-down with the surface area heuristic; the two
/// halves of a large split are built in parallel, which leaves the result
/// the same.
fn build_subtree(
    input: &BuildInput,
    ids: &mut [u32],
    scratch: &mut [u32],
    start: usize,
    depth: usize,
    bounds: Bounds,
) -> (Node, Vec<Node>) {
    let Bounds { lo, hi, clo, chi } = bounds;
    let leaf = Node {
        lo,
        hi,
        start: start as u32,
        count: ids.len() as u32,
        right: 0,
    };
    let extent = chi - clo;
    if ids.len() <= LEAF_SIZE || extent.max_element() <= 0.0 {
        return (leaf, Vec::new());
    }
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let sah = if depth < MAX_DEPTH {
        sah_split(ids, input, axis, clo[axis], extent[axis])
    } else {
        None
    };
    let centroids = input.centroids;
    let (mid, left_bounds, right_bounds) = match sah {
        Some(Split { bin, lefts }) => {
            // Partition by bin, keeping each side's order stable so the
            // build is deterministic (the bin as `sah_split` computed it,
            // which also counted the left side).
            let scale = SAH_BINS as f32 / extent[axis];
            let left_of = |i: u32| {
                let b = ((centroids[i as usize][axis] - clo[axis]) * scale) as usize;
                b.min(SAH_BINS - 1) <= bin
            };
            // Each side's bounds as its triangles are placed, in the
            // order the side keeps them.
            let (mut l, mut r) = (0, lefts);
            let (mut left_bounds, mut right_bounds) = (Bounds::EMPTY, Bounds::EMPTY);
            for &i in ids.iter() {
                if left_of(i) {
                    scratch[l] = i;
                    l += 1;
                    left_bounds.add(input, i);
                } else {
                    scratch[r] = i;
                    r += 1;
                    right_bounds.add(input, i);
                }
            }
            debug_assert_eq!(l, lefts, "the bins' count is the partition's");
            ids.copy_from_slice(&scratch[..ids.len()]);
            (lefts, left_bounds, right_bounds)
        }
        None => {
            let mid = ids.len() / 2;
            ids.select_nth_unstable_by(mid, |&a, &b| {
                centroids[a as usize][axis]
                    .total_cmp(&centroids[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let (left, right) = ids.split_at(mid);
            (mid, Bounds::of(input, left), Bounds::of(input, right))
        }
    };
    let parallel = mid.min(ids.len() - mid) > PARALLEL_BUILD;
    let (left_ids, right_ids) = ids.split_at_mut(mid);
    let (left_scratch, right_scratch) = scratch.split_at_mut(mid);
    let mut build_left =
        move || build_subtree(input, left_ids, left_scratch, start, depth + 1, left_bounds);
    let mut build_right = move || {
        build_subtree(
            input,
            right_ids,
            right_scratch,
            start + mid,
            depth + 1,
            right_bounds,
        )
    };
    let ((left, below_left), (right, below_right)) = if parallel {
        rayon::join(build_left, build_right)
    } else {
        (build_left(), build_right())
    };
    // This list: [left, right, below the left…, below the right…].
    let left_base = 2;
    let right_base = 2 + below_left.len();
    let mut below = Vec::with_capacity(2 + below_left.len() + below_right.len());
    below.push(left.shifted(left_base));
    below.push(right.shifted(right_base));
    below.extend(below_left.iter().map(|node| node.shifted(left_base)));
    below.extend(below_right.iter().map(|node| node.shifted(right_base)));
    let inner = Node {
        start: 0,
        count: 0,
        right: 1,
        ..leaf
    };
    (inner, below)
}

/// The `child` of an unused lane of a [`Node4`].
const NO_CHILD: u32 = u32::MAX;

/// A node of the collapsed hierarchy: four children's boxes by axis and
/// lane, and per lane either an inner node (`count` 0, `child` its index)
/// or a leaf (`count` triangles from `child` in `order`). Unused lanes
/// have `child` NO_CHILD.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Node4 {
    lo: [[f32; 4]; 3],
    hi: [[f32; 4]; 3],
    child: [u32; 4],
    count: [u32; 4],
}

/// The binary hierarchy with every inner node given up to four
/// descendants as children: the child of largest surface area is opened
/// until there are four (the usual collapse, e.g. Wald et al. 2008), so
/// a ray tests the same boxes as in the binary tree, minus the skipped
/// levels', and reaches every leaf the binary tree would.
fn collapse(binary: &[Node]) -> Vec<Node4> {
    // Unused lanes: a box at infinity, which no slab test enters (an
    // inverted box would pass, every slab then spanning −∞..∞), and no
    // child.
    let empty = Node4 {
        lo: [[f32::INFINITY; 4]; 3],
        hi: [[f32::INFINITY; 4]; 3],
        child: [NO_CHILD; 4],
        count: [0; 4],
    };
    let is_leaf = |b: usize| binary[b].count > 0;
    let mut out = vec![empty];
    let mut stack = vec![(0usize, 0usize)];
    while let Some((b, o)) = stack.pop() {
        let mut kids: Vec<usize> = if is_leaf(b) {
            vec![b]
        } else {
            vec![binary[b].start as usize, binary[b].right as usize]
        };
        while kids.len() < 4 {
            let widest = kids
                .iter()
                .enumerate()
                .filter(|&(_, &k)| !is_leaf(k))
                .max_by(|x, y| {
                    let area = |k: usize| half_area(binary[k].lo, binary[k].hi);
                    area(*x.1).total_cmp(&area(*y.1))
                })
                .map(|(i, _)| i);
            let Some(i) = widest else { break };
            let k = kids.remove(i);
            kids.insert(i, binary[k].right as usize);
            kids.insert(i, binary[k].start as usize);
        }
        let mut node = empty;
        for (lane, &k) in kids.iter().enumerate() {
            for axis in 0..3 {
                node.lo[axis][lane] = binary[k].lo[axis];
                node.hi[axis][lane] = binary[k].hi[axis];
            }
            if is_leaf(k) {
                node.child[lane] = binary[k].start;
                node.count[lane] = binary[k].count;
            } else {
                node.child[lane] = out.len() as u32;
                out.push(empty);
                stack.push((k, out.len() - 1));
            }
        }
        out[o] = node;
    }
    out
}

/// The triangle that blocked a previous shadow ray, for
/// [`Bvh::occluded_remembering`]; [`Occluder::NONE`] to start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occluder(u32);

impl Occluder {
    pub const NONE: Occluder = Occluder(u32::MAX);
}

/// Surface area of a box (half of it: only ratios matter).
fn half_area(lo: Vec3, hi: Vec3) -> f32 {
    let d = (hi - lo).max(Vec3::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// A split of a node's triangles: the last bin of the left side, and how
/// many triangles fall there.
struct Split {
    bin: usize,
    lefts: usize,
}

/// The SAH's best split of `ids` along `axis`, or None when every split
/// costs more than a leaf (or puts every triangle on one side).
fn sah_split(ids: &[u32], input: &BuildInput, axis: usize, lo: f32, extent: f32) -> Option<Split> {
    let scale = SAH_BINS as f32 / extent;
    let empty = (
        Vec3::splat(f32::INFINITY),
        Vec3::splat(f32::NEG_INFINITY),
        0usize,
    );
    let mut bins = [empty; SAH_BINS];
    for &i in ids {
        let b = (((input.centroids[i as usize][axis] - lo) * scale) as usize).min(SAH_BINS - 1);
        let (blo, bhi) = input.boxes[i as usize];
        bins[b].0 = bins[b].0.min(blo);
        bins[b].1 = bins[b].1.max(bhi);
        bins[b].2 += 1;
    }
    // Sweeps from the left and the right: area × count of each side.
    let mut left_cost = [0.0f32; SAH_BINS];
    let mut left_count = [0usize; SAH_BINS];
    let mut acc = empty;
    for b in 0..SAH_BINS {
        acc = (
            acc.0.min(bins[b].0),
            acc.1.max(bins[b].1),
            acc.2 + bins[b].2,
        );
        left_count[b] = acc.2;
        left_cost[b] = if acc.2 > 0 {
            half_area(acc.0, acc.1) * acc.2 as f32
        } else {
            0.0
        };
    }
    let total = acc;
    let mut best: Option<(f32, usize)> = None;
    let mut acc = empty;
    for b in (1..SAH_BINS).rev() {
        acc = (
            acc.0.min(bins[b].0),
            acc.1.max(bins[b].1),
            acc.2 + bins[b].2,
        );
        if acc.2 == 0 || acc.2 == total.2 {
            continue;
        }
        let cost = left_cost[b - 1] + half_area(acc.0, acc.1) * acc.2 as f32;
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, b - 1));
        }
    }
    // A leaf costs N intersections over the whole box; a split, one more
    // box test (counted as one intersection) plus its sides'.
    let leaf = half_area(total.0, total.1) * total.2 as f32;
    match best {
        Some((cost, b)) if cost + half_area(total.0, total.1) < leaf => Some(Split {
            bin: b,
            lefts: left_count[b],
        }),
        _ => None,
    }
}

/// [`hit`], with the hit's distance.
fn hit_at(tri: &[Vec3; 3], o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
    let [a, e1, e2] = *tri;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0 && t < t_max).then_some(t)
}

/// Möller–Trumbore: does the ray hit the triangle at 0 < t < t_max?
#[inline]
fn hit(tri: &[Vec3; 3], o: Vec3, d: Vec3, t_max: f32) -> bool {
    hit_at(tri, o, d, t_max).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20 × 20 grid of small triangles, one in the lower-left half of
    /// each 0.1 cell near the plane z = 1; in column i the first corner is
    /// raised by `tilt`·i.
    fn triangle_grid(tilt: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let base = positions.len() as u32;
                let (x, y) = (i as f32 * 0.1, j as f32 * 0.1);
                positions.push(Vec3::new(x, y, 1.0 + tilt * i as f32));
                positions.push(Vec3::new(x + 0.1, y, 1.0));
                positions.push(Vec3::new(x, y + 0.1, 1.0));
                triangles.push([base, base + 1, base + 2]);
            }
        }
        (positions, triangles)
    }

    #[test]
    fn finds_the_blocker_and_respects_ignore_and_range() {
        // A grid of small triangles in the plane z = 1.
        let (positions, triangles) = triangle_grid(0.0);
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

    /// The build splits large subtrees over threads: on one thread and on
    /// two it gives the same tree, node for node, over a soup big enough
    /// to split in parallel several levels down.
    #[test]
    fn build_is_the_same_on_any_thread_count() {
        let mut rng = crate::test_rng::XorShift::new(99);
        let mut rnd = move || rng.unit_f32();
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for t in 0..40_000u32 {
            let c = Vec3::new(rnd(), rnd(), rnd()) * 10.0;
            for _ in 0..3 {
                positions.push(c + Vec3::new(rnd(), rnd(), rnd()) * 0.1);
            }
            triangles.push([3 * t, 3 * t + 1, 3 * t + 2]);
        }
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| Bvh::build(&positions, &triangles))
        };
        let (one, two) = (on(1), on(2));
        assert!(one.nodes.len() > 2_000, "{} nodes", one.nodes.len());
        assert!(one.nodes == two.nodes, "the collapsed nodes differ");
        assert_eq!(one.order, two.order);
    }

    /// The traversal stack is last in, first out across its spill.
    #[test]
    fn traversal_stack_spills_in_order() {
        let mut stack = TraversalStack::with_root();
        for node in 1..=200u32 {
            stack.push(node);
        }
        for node in (0..=200u32).rev() {
            assert_eq!(stack.pop(), Some(node));
        }
        assert_eq!(stack.pop(), None);
    }

    /// Against every triangle tested in turn: a soup of random triangles
    /// (overlapping boxes, mixed sizes, enough for several levels of the
    /// four-wide tree) and random segments give the same answers.
    #[test]
    fn agrees_with_testing_every_triangle() {
        let mut seed = 12345u64;
        let mut rand = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64) as f32
        };
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..3000u32 {
            let c = Vec3::new(rand(), rand(), rand()) * 10.0;
            let size = if i % 10 == 0 { 2.0 } else { 0.3 };
            for _ in 0..3 {
                positions.push(c + (Vec3::new(rand(), rand(), rand()) - 0.5) * size);
            }
            triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let bvh = Bvh::build(&positions, &triangles);
        let (mut blocked, mut last) = (0, Occluder::NONE);
        for k in 0..3000u32 {
            let o = DVec3::new(rand() as f64, rand() as f64, rand() as f64) * 10.0;
            let dir = (DVec3::new(rand() as f64, rand() as f64, rand() as f64) - 0.5).normalize();
            let reach = 3.0 * rand() as f64;
            let ignore = [k];
            let brute = triangles.iter().enumerate().any(|(t, tri)| {
                let [a, b, c] = tri.map(|v| positions[v as usize]);
                t as u32 != k && hit(&[a, b - a, c - a], o.as_vec3(), dir.as_vec3(), reach as f32)
            });
            assert_eq!(bvh.occluded(o, dir, reach, &ignore), brute, "ray {k}");
            assert_eq!(
                bvh.occluded_remembering(o, dir, reach, &ignore, &mut last),
                brute,
                "ray {k}, remembering"
            );
            // A filter that takes every hit changes nothing; one that
            // rejects the triangles of odd id, and hits nearer than half
            // the reach, blocks exactly where a hit of even id lies
            // beyond that.
            assert_eq!(
                bvh.occluded_where(o, dir, reach, &ignore, &|_, _| true),
                brute
            );
            let filtered = triangles.iter().enumerate().any(|(t, tri)| {
                let [a, b, c] = tri.map(|v| positions[v as usize]);
                t as u32 != k
                    && t % 2 == 0
                    && hit_at(&[a, b - a, c - a], o.as_vec3(), dir.as_vec3(), reach as f32)
                        .is_some_and(|h| h as f64 >= 0.5 * reach)
            });
            assert_eq!(
                bvh.occluded_where(o, dir, reach, &ignore, &|t, h| t % 2 == 0
                    && h >= 0.5 * reach),
                filtered,
                "ray {k}, filtered"
            );
            blocked += brute as usize;
        }
        assert!(blocked > 300 && blocked < 2700, "{blocked} of 3000 blocked");
    }

    /// The remembered occluder changes the work, never the answer: the
    /// same rays through the grid give the same results whatever triangle
    /// is remembered (the right one, a wrong one, an ignored one, none).
    #[test]
    fn remembered_occluder_never_changes_the_answer() {
        let (positions, triangles) = triangle_grid(0.01);
        let bvh = Bvh::build(&positions, &triangles);
        let mut last = Occluder::NONE;
        let mut blocked = 0;
        for k in 0..2000u32 {
            // A fan of rays from below, some blocked, some through the gaps.
            let o = DVec3::new((k % 47) as f64 * 0.043, (k % 43) as f64 * 0.047, 0.0);
            let dir = DVec3::new(0.1 * ((k % 7) as f64 - 3.0), 0.05, 1.0).normalize();
            let ignore = [k % 400];
            let expected = bvh.occluded(o, dir, 10.0, &ignore);
            blocked += expected as usize;
            // Whatever was remembered last (a neighbour's blocker), and
            // deliberately stale or out-of-range values.
            let ignored_at = bvh.order.iter().position(|&t| t == ignore[0]).unwrap() as u32;
            for mut guess in [
                last,
                Occluder::NONE,
                Occluder(k % 400),
                Occluder(ignored_at),
                Occluder(u32::MAX - 1),
            ] {
                assert_eq!(
                    bvh.occluded_remembering(o, dir, 10.0, &ignore, &mut guess),
                    expected,
                    "ray {k}"
                );
            }
            bvh.occluded_remembering(o, dir, 10.0, &ignore, &mut last);
        }
        assert!(blocked > 500 && blocked < 1900, "{blocked} of 2000 blocked");
    }
}
