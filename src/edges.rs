//! Stage 3, detect edges: build welded edge topology and find the feature
//! edges, where the angle between two faces' normals exceeds a threshold.
//!
//! Conventions (the annotation schema relies on them):
//! - a manifold edge has exactly two faces; A is the one with the lower mesh
//!   triangle index, B the other;
//! - the edge is oriented P0 → P1 so that, with T = (P1 − P0)/|P1 − P0|,
//!   U = nA and W = T × U, the normal of face B is nB = cos θ·U + sin θ·W
//!   with θ = acos(nA·nB) ∈ (0, π): the fillet's normals sweep φ ∈ [0, θ]
//!   (the fillet model of the README, "The edge frame");
//! - convex means face B falls away below face A's plane (a ridge), concave
//!   means it rises above it (a valley, a cove once filleted).

use glam::{DVec3, Vec3};

/// "No neighbour" in [`Topology::neighbours`].
pub const NONE: u32 = u32::MAX;

/// Options for edge detection.
#[derive(Clone, Debug)]
pub struct DetectOptions {
    /// An edge is a feature when the angle between its faces' normals is
    /// strictly greater than this, in degrees. Default 30°, the default of
    /// Blender's Bevel modifier and of Select Sharp Edges.
    pub angle_deg: f64,
    /// Welded triangles whose height is below this (mesh units) are
    /// degenerate: ignored for normals and topology.
    pub degenerate_height: f64,
}

impl Default for DetectOptions {
    fn default() -> Self {
        DetectOptions {
            angle_deg: 30.0,
            degenerate_height: 0.0,
        }
    }
}

/// Convex or concave.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeKind {
    Convex,
    Concave,
}

/// A feature edge between two faces, in the oriented frame described in the
/// module documentation.
#[derive(Clone, Debug)]
pub struct FeatureEdge {
    /// Welded vertex ids of P0 and P1.
    pub vertices: [u32; 2],
    /// Mesh triangle indices of faces A and B.
    pub faces: [u32; 2],
    /// Which side of each face's triangle the edge is (0: v0v1, 1: v1v2, 2: v2v0).
    pub slots: [u8; 2],
    /// Unit outward normals of A and B. In a closed piece they point out of
    /// the solid whatever the winding (an inside-out or partly flipped
    /// solid is turned, by its signed volume); in an open one they follow A's
    /// winding, B's flipped when the two faces' windings disagree.
    pub normal_a: Vec3,
    pub normal_b: Vec3,
    /// Turning angle θ = acos(nA·nB), radians.
    pub angle: f64,
    pub kind: EdgeKind,
    /// The two faces traverse the edge in the same direction: their
    /// windings disagree, so B's normal was flipped (in an open piece the
    /// convexity then rests on A's winding).
    pub inconsistent_winding: bool,
}

/// Counts by edge kind for one mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeCounts {
    pub convex: usize,
    pub concave: usize,
    /// Edges with exactly one face.
    pub boundary: usize,
    /// Edges with more than two faces: skipped, never filleted.
    pub non_manifold: usize,
    /// Manifold edges below the angle threshold (including planar diagonals).
    pub smooth: usize,
    /// Edges over the angle threshold whose two faces share the file's
    /// shading normals at both ends: smooth-shaded, so not features.
    pub smooth_shaded: usize,
    /// Triangles ignored because they are degenerate after welding.
    pub degenerate_triangles: usize,
    /// Feature edges whose faces disagree on orientation.
    pub inconsistent_winding: usize,
}

impl EdgeCounts {
    pub fn add(&mut self, other: &EdgeCounts) {
        self.convex += other.convex;
        self.concave += other.concave;
        self.boundary += other.boundary;
        self.non_manifold += other.non_manifold;
        self.smooth += other.smooth;
        self.smooth_shaded += other.smooth_shaded;
        self.degenerate_triangles += other.degenerate_triangles;
        self.inconsistent_winding += other.inconsistent_winding;
    }
}

/// Welded triangle topology of one mesh.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// Welded positions.
    pub positions: Vec<Vec3>,
    /// Triangles in welded vertex ids, in mesh triangle order.
    pub triangles: Vec<[u32; 3]>,
    /// Unit face normals (zero for degenerate triangles).
    pub normals: Vec<DVec3>,
    /// Per triangle and side (slot s joins corners s and s+1): the
    /// neighbouring triangle across it when the edge is manifold, else NONE.
    pub neighbours: Vec<[u32; 3]>,
    /// Per triangle and side: true when that edge is a feature edge.
    pub is_feature: Vec<[bool; 3]>,
}

/// Feature edges and topology of one mesh.
#[derive(Clone, Debug, Default)]
pub struct Detected {
    pub topology: Topology,
    pub edges: Vec<FeatureEdge>,
    pub counts: EdgeCounts,
}

/// Unit normal of triangle `t`, or `None` when its height is at or below
/// `min_height` (or its area is zero to rounding).
fn face_normal(p: [DVec3; 3], min_height: f64) -> Option<DVec3> {
    let cross = (p[1] - p[0]).cross(p[2] - p[0]);
    let twice_area = cross.length();
    let longest = (p[1] - p[0])
        .length_squared()
        .max((p[2] - p[1]).length_squared())
        .max((p[0] - p[2]).length_squared())
        .sqrt();
    // Height over the longest side = 2·area / longest.
    if twice_area <= 1e-12 * longest * longest || twice_area <= min_height * longest {
        return None;
    }
    Some(cross / twice_area)
}

/// The half-edges of the `triangles` that `keep` keeps, grouped by
/// undirected edge: bucket v, `half[start[v]..start[v + 1]]`, holds for
/// every half-edge whose lower vertex id is v its higher vertex id and
/// 3·triangle + side (side s joins corners s and s + 1), sorted, so each
/// run of one higher vertex is one edge with its triangles in order. A
/// counting sort by the lower vertex (CSR buckets), then a small sort of
/// each bucket.
pub(crate) fn half_edges_by_edge(
    vertex_count: usize,
    triangles: &[[u32; 3]],
    keep: impl Fn(usize) -> bool,
) -> (Vec<u32>, Vec<(u32, u32)>) {
    let mut start = vec![0u32; vertex_count + 1];
    for (f, t) in triangles.iter().enumerate() {
        if keep(f) {
            for s in 0..3 {
                start[t[s].min(t[(s + 1) % 3]) as usize + 1] += 1;
            }
        }
    }
    for v in 0..vertex_count {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut half: Vec<(u32, u32)> = vec![(0, 0); start[vertex_count] as usize];
    for (f, t) in triangles.iter().enumerate() {
        if keep(f) {
            for s in 0..3 {
                let (a, b) = (t[s], t[(s + 1) % 3]);
                let bucket = &mut fill[a.min(b) as usize];
                half[*bucket as usize] = (a.max(b), (3 * f + s) as u32);
                *bucket += 1;
            }
        }
    }
    for v in 0..vertex_count {
        half[start[v] as usize..start[v + 1] as usize].sort_unstable();
    }
    (start, half)
}

/// Per triangle, +1 or −1: the sign that turns its wound normal out of the
/// solid it bounds.
///
/// Triangles joined across manifold edges form pieces. A piece none of
/// whose sides lacks a neighbour (no boundary, no non-manifold edge) is
/// closed. Its triangles are given orientations that agree across every
/// shared edge, by a breadth-first walk from its first triangle: two
/// triangles agree when they traverse their shared edge in opposite
/// directions. The signed volume ∑ s·(a − o)·((b − o) × (c − o))/6 of the
/// piece so oriented then says which way is out. Open pieces (a sheet has
/// no inside), non-orientable ones and pieces of no volume keep their
/// winding: +1.
fn outward_signs(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    normals: &[DVec3],
    neighbours: &[[u32; 3]],
) -> Vec<i8> {
    let n = triangles.len();
    let mut sign = vec![0i8; n];
    let mut outward = vec![1i8; n];
    let mut piece: Vec<usize> = Vec::new();
    let pos = |v: u32| positions[v as usize].as_dvec3();
    for seed in 0..n {
        if sign[seed] != 0 || normals[seed] == DVec3::ZERO {
            continue;
        }
        piece.clear();
        piece.push(seed);
        sign[seed] = 1;
        let (mut closed, mut orientable) = (true, true);
        let mut next = 0;
        while next < piece.len() {
            let f = piece[next];
            next += 1;
            let t = triangles[f];
            for k in 0..3 {
                let g = neighbours[f][k];
                if g == NONE {
                    closed = false;
                    continue;
                }
                let g = g as usize;
                let (a0, a1) = (t[k], t[(k + 1) % 3]);
                let tg = triangles[g];
                let same_direction = (0..3).any(|j| tg[j] == a0 && tg[(j + 1) % 3] == a1);
                let agreeing = if same_direction { -sign[f] } else { sign[f] };
                if sign[g] == 0 {
                    sign[g] = agreeing;
                    piece.push(g);
                } else if sign[g] != agreeing {
                    orientable = false;
                }
            }
        }
        if !(closed && orientable) {
            continue;
        }
        let o = pos(triangles[seed][0]);
        let (mut volume, mut lo, mut hi) = (0.0, o, o);
        for &f in &piece {
            let [a, b, c] = triangles[f].map(pos);
            volume += f64::from(sign[f]) * (a - o).dot((b - o).cross(c - o)) / 6.0;
            lo = lo.min(a).min(b).min(c);
            hi = hi.max(a).max(b).max(c);
        }
        let size = (hi - lo).length();
        if volume.abs() <= 1e-9 * size * size * size {
            continue;
        }
        let out = if volume > 0.0 { 1 } else { -1 };
        for &f in &piece {
            outward[f] = out * sign[f];
        }
    }
    outward
}

/// The file's shading normals at every triangle corner: `normals[v]` for
/// corner v of `triangles` (the mesh's own vertex ids, before welding, in
/// mesh triangle order).
#[derive(Clone, Copy, Debug)]
pub struct CornerNormals<'a> {
    pub triangles: &'a [[u32; 3]],
    pub normals: &'a [Vec3],
}

/// Two corner normals within this cosine (1°) are one shared normal: the
/// file shades the surface smooth across the edge. Normals split at a crease
/// differ by about its turning angle, above the feature threshold.
const SHARED_NORMAL_COS: f32 = 0.999_847_7;

impl CornerNormals<'_> {
    /// Whether faces `fa` and `fb` share their shading normal at welded
    /// vertex `v`, a corner of both (`ta` and `tb` their welded corners,
    /// in the order of their corners in `triangles`).
    fn shared_at(&self, v: u32, (fa, ta): (usize, [u32; 3]), (fb, tb): (usize, [u32; 3])) -> bool {
        let at = |f: usize, t: [u32; 3]| {
            let k = t.iter().position(|&c| c == v)?;
            let n = *self.normals.get(*self.triangles.get(f)?.get(k)? as usize)?;
            n.try_normalize()
        };
        match (at(fa, ta), at(fb, tb)) {
            (Some(a), Some(b)) => a.dot(b) >= SHARED_NORMAL_COS,
            _ => false,
        }
    }
}

/// Detect the feature edges of a welded mesh by angle alone
/// ([`detect_shaded`] without the file's normals).
pub fn detect(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>, options: &DetectOptions) -> Detected {
    detect_shaded(positions, triangles, None, options)
}

/// Detect the feature edges of a welded mesh.
///
/// An edge is a feature when the angle between its faces' normals exceeds
/// the threshold, unless `shading` (the file's normals) shades the surface
/// smooth across it: the two faces share their corner normals at both of
/// its ends (a coarse tessellation of a smooth surface, which the file
/// means to look smooth; counted as `smooth_shaded`). Without `shading`,
/// by angle alone.
///
/// `positions` are the welded positions and `triangles` index them (mesh
/// triangle order). Triangles with a repeated vertex or below the
/// degenerate height are left out of the topology. Runs in O(n log n) for n
/// triangles (one sort of the 3n half-edges).
pub fn detect_shaded(
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    shading: Option<CornerNormals>,
    options: &DetectOptions,
) -> Detected {
    let n = triangles.len();
    let mut counts = EdgeCounts::default();
    let pos = |i: u32| positions[i as usize].as_dvec3();
    let normals: Vec<DVec3> = triangles
        .iter()
        .map(|t| {
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return DVec3::ZERO;
            }
            face_normal([pos(t[0]), pos(t[1]), pos(t[2])], options.degenerate_height)
                .unwrap_or(DVec3::ZERO)
        })
        .collect();
    counts.degenerate_triangles = normals.iter().filter(|n| **n == DVec3::ZERO).count();

    let vertex_count = positions.len();
    let (start, half) = half_edges_by_edge(vertex_count, &triangles, |f| normals[f] != DVec3::ZERO);

    let mut neighbours = vec![[NONE; 3]; n];
    let mut is_feature = vec![[false; 3]; n];
    let threshold = options.angle_deg.to_radians();
    let mut edges = Vec::new();
    // Each (bucket, run of equal higher vertex) is one undirected edge.
    for v in 0..vertex_count {
        let (lo, hi) = (start[v] as usize, start[v + 1] as usize);
        let mut i = lo;
        while i < hi {
            let mut j = i + 1;
            while j < hi && half[j].0 == half[i].0 {
                j += 1;
            }
            match j - i {
                1 => counts.boundary += 1,
                2 => {
                    let side = |h: (u32, u32)| (h.1 as usize / 3, h.1 as usize % 3);
                    let (fa, sa) = side(half[i]);
                    let (fb, sb) = side(half[i + 1]);
                    neighbours[fa][sa] = fb as u32;
                    neighbours[fb][sb] = fa as u32;
                    let ta = triangles[fa];
                    let tb = triangles[fb];
                    // Direction in which A traverses the edge.
                    let (a0, a1) = (ta[sa], ta[(sa + 1) % 3]);
                    let same_direction = tb[sb] == a0;
                    let na = normals[fa];
                    let mut nb = normals[fb];
                    if same_direction {
                        nb = -nb;
                    }
                    let angle = na.dot(nb).clamp(-1.0, 1.0).acos();
                    let smooth_shaded = angle > threshold
                        && shading.is_some_and(|s| {
                            [a0, a1].iter().all(|&v| s.shared_at(v, (fa, ta), (fb, tb)))
                        });
                    if smooth_shaded {
                        counts.smooth_shaded += 1;
                    } else if angle > threshold {
                        is_feature[fa][sa] = true;
                        is_feature[fb][sb] = true;
                        // Convexity: where does B's far corner lie relative to A's plane?
                        let far_b = pos(tb[(sb + 2) % 3]);
                        let far_a = pos(ta[(sa + 2) % 3]);
                        let p0 = pos(a0);
                        let rise = na.dot(far_b - p0) + nb.dot(far_a - p0);
                        let kind = if rise > 0.0 {
                            EdgeKind::Concave
                        } else {
                            EdgeKind::Convex
                        };
                        // Orient so that (T × nA)·nB > 0.
                        let t = pos(a1) - p0;
                        let vertices = if t.cross(na).dot(nb) >= 0.0 {
                            [a0, a1]
                        } else {
                            [a1, a0]
                        };
                        match kind {
                            EdgeKind::Convex => counts.convex += 1,
                            EdgeKind::Concave => counts.concave += 1,
                        }
                        if same_direction {
                            counts.inconsistent_winding += 1;
                        }
                        edges.push(FeatureEdge {
                            vertices,
                            faces: [fa as u32, fb as u32],
                            slots: [sa as u8, sb as u8],
                            normal_a: na.as_vec3(),
                            normal_b: nb.as_vec3(),
                            angle,
                            kind,
                            inconsistent_winding: same_direction,
                        });
                    } else {
                        counts.smooth += 1;
                    }
                }
                _ => counts.non_manifold += 1,
            }
            i = j;
        }
    }
    // Turn the feature edges of closed pieces wound inside out (wholly or
    // in part) to the solid's outside: the normals are outward ones, and
    // a ridge stays convex whatever the winding.
    let outward = outward_signs(&positions, &triangles, &normals, &neighbours);
    for e in &mut edges {
        if outward[e.faces[0] as usize] < 0 {
            e.normal_a = -e.normal_a;
            e.normal_b = -e.normal_b;
            e.kind = match e.kind {
                EdgeKind::Convex => {
                    counts.convex -= 1;
                    counts.concave += 1;
                    EdgeKind::Concave
                }
                EdgeKind::Concave => {
                    counts.concave -= 1;
                    counts.convex += 1;
                    EdgeKind::Convex
                }
            };
        }
    }
    Detected {
        topology: Topology {
            positions,
            triangles,
            normals,
            neighbours,
            is_feature,
        },
        edges,
        counts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube, 12 outward-wound triangles.
    fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        let quads = [
            [0, 2, 3, 1], // z = 0, normal −z
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (p, t)
    }

    #[test]
    fn cube_has_twelve_convex_right_angles() {
        let (p, t) = cube();
        let d = detect(p, t, &DetectOptions::default());
        assert_eq!(d.counts.convex, 12);
        assert_eq!(
            d.counts.concave + d.counts.boundary + d.counts.non_manifold,
            0
        );
        assert_eq!(d.counts.smooth, 6, "the six quad diagonals");
        for e in &d.edges {
            assert!((e.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
            let p0 = d.topology.positions[e.vertices[0] as usize];
            let p1 = d.topology.positions[e.vertices[1] as usize];
            let t = (p1 - p0).normalize();
            // Frame check: nB = cos θ U + sin θ W, W = T × U.
            let w = t.cross(e.normal_a);
            assert!((w - e.normal_b).length() < 1e-6);
        }
    }

    #[test]
    fn boundary_non_manifold_and_degenerate_are_counted_apart() {
        let (p, t) = cube();
        // An open box: drop the two triangles of the top face (z = 1).
        let open: Vec<[u32; 3]> = t
            .iter()
            .copied()
            .filter(|tri| !tri.iter().all(|&v| v >= 4))
            .collect();
        let d = detect(p.clone(), open, &DetectOptions::default());
        assert_eq!((d.counts.boundary, d.counts.convex), (4, 8));
        // A fin: a third face on the edge 0–1 makes it non-manifold.
        let mut fin = p.clone();
        fin.push(Vec3::new(0.5, -1.0, 0.0));
        let mut t2 = t.clone();
        t2.push([0, 1, 8]);
        let d = detect(fin, t2, &DetectOptions::default());
        assert_eq!(d.counts.non_manifold, 1);
        assert_eq!(
            d.counts.convex, 11,
            "the edge with three faces is not filleted"
        );
        // A collinear sliver is ignored for normals and topology.
        let mut sliver = p.clone();
        sliver.push(Vec3::new(0.5, 0.0, 0.0));
        let mut t3 = t.clone();
        t3.push([0, 8, 1]);
        let d = detect(
            sliver,
            t3,
            &DetectOptions {
                degenerate_height: 1e-6,
                ..Default::default()
            },
        );
        assert_eq!(d.counts.degenerate_triangles, 1);
        assert_eq!(d.counts.convex, 12);
    }

    /// Each edge's normals and kind, keyed by its vertices (sorted).
    fn by_vertices(d: &Detected) -> Vec<([u32; 2], Vec3, Vec3, EdgeKind)> {
        let mut out: Vec<_> = d
            .edges
            .iter()
            .map(|e| {
                let mut v = e.vertices;
                v.sort_unstable();
                (v, e.normal_a, e.normal_b, e.kind)
            })
            .collect();
        out.sort_by_key(|e| e.0);
        out
    }

    /// A closed box wound inside out, wholly or in part, is still a box: its
    /// ridges are convex and its normals point out of it, the same edge for
    /// edge as the outward-wound box's (mirrored CAD parts and meshes with
    /// flipped faces are wound so).
    #[test]
    fn inside_out_and_partly_flipped_boxes_are_turned_outward() {
        let (p, t) = cube();
        let want = by_vertices(&detect(p.clone(), t.clone(), &DetectOptions::default()));
        let inside_out: Vec<[u32; 3]> = t.iter().map(|tri| [tri[0], tri[2], tri[1]]).collect();
        // One face (both its triangles) and one lone triangle flipped: the
        // face's four ridges and two of the triangle's sides (the third is
        // its quad's diagonal) then join disagreeing windings.
        let mut partly = t.clone();
        for f in [2, 3, 7] {
            partly[f].swap(1, 2);
        }
        for (name, tris, disagreeing) in [("inside out", inside_out, 0), ("partly", partly, 6)] {
            let d = detect(p.clone(), tris, &DetectOptions::default());
            assert_eq!(d.counts.convex, 12, "{name}");
            assert_eq!(d.counts.concave, 0, "{name}");
            assert_eq!(d.counts.inconsistent_winding, disagreeing, "{name}");
            let got = by_vertices(&d);
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.0, w.0, "{name}");
                assert!(
                    (g.1 - w.1).length() < 1e-6 && (g.2 - w.2).length() < 1e-6,
                    "{name}: {g:?} vs {w:?}"
                );
                assert_eq!(g.3, w.3, "{name}");
            }
        }
    }

    /// An octagonal prism whose walls share their normals (smooth-shaded, as
    /// a CAD exporter writes a coarse cylinder), its caps split from them:
    /// with the file's normals the eight 45° wall seams are no features and
    /// the sixteen rims are; by angle alone all 24 are. Walls split at every
    /// seam (flat-shaded facets) keep all 24 either way.
    #[test]
    fn shared_normals_keep_smooth_shaded_seams_out() {
        let octagon = crate::parts::circle(glam::Vec2::ZERO, 1.0, 8);
        for (smooth_deg, want) in [(60.0, (16, 8)), (30.0, (24, 0))] {
            let part = crate::parts::extrude(&octagon, &[], 0.5, smooth_deg);
            let welded = crate::weld::weld(&part.positions, 1e-6);
            let original: Vec<[u32; 3]> =
                part.indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
            let tris: Vec<[u32; 3]> = original
                .iter()
                .map(|t| t.map(|v| welded.remap[v as usize]))
                .collect();
            let shading = CornerNormals {
                triangles: &original,
                normals: &part.normals,
            };
            let options = DetectOptions::default();
            let d = detect_shaded(
                welded.positions.clone(),
                tris.clone(),
                Some(shading),
                &options,
            );
            let got = (d.counts.convex, d.counts.smooth_shaded);
            assert_eq!(got, want, "walls smooth below {smooth_deg}°");
            assert_eq!(d.edges.len(), want.0);
            let d = detect(welded.positions, tris, &options);
            assert_eq!((d.counts.convex, d.counts.smooth_shaded), (24, 0));
        }
    }

    /// A sheet has no inside: an open box (its top removed) keeps its
    /// winding, so wound inside out its rim and walls read as valleys.
    #[test]
    fn open_pieces_keep_their_winding() {
        let (p, t) = cube();
        let open: Vec<[u32; 3]> = t[..2].iter().chain(&t[4..]).copied().collect();
        let d = detect(p.clone(), open.clone(), &DetectOptions::default());
        assert_eq!(
            (d.counts.convex, d.counts.concave, d.counts.boundary),
            (8, 0, 4)
        );
        let flipped: Vec<[u32; 3]> = open.iter().map(|tri| [tri[0], tri[2], tri[1]]).collect();
        let d = detect(p, flipped, &DetectOptions::default());
        assert_eq!(
            (d.counts.convex, d.counts.concave, d.counts.boundary),
            (0, 8, 4)
        );
    }
}
