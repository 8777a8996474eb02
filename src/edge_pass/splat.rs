//! The luminous wireframe: every annotated edge's fillet drawn as a bundle
//! of bands, each carrying exactly the flux that its slice of the fillet
//! reflects, split over pixels by exact box-filter coverage.
//!
//! For edge P0→P1 with frame (U, W), sweep [φ0, φ1] and radius r, the
//! fillet point at angle φ and edge parameter t is
//!   convex:  X = P(t) − b r / cos(θ/2) + r N(φ)
//!   concave: X = P(t) + b r / cos(θ/2) − r N(φ)
//! with b = N((φ0 + φ1)/2) the bisector and θ = φ1 − φ0 (physics notes §1);
//! the surface normal is N(φ) in both cases. The sweep is cut into slices
//! no wider than 0.2 px on screen and 0.2 rad of φ, each of two equal
//! cells of φ; a slice is walked along the edge in
//! steps of at most half a pixel. At nodes along the edge (close enough
//! that each light's half vector turns by at most 5% of the lobe's width
//! between them, and at most 8 px apart; the steps interpolate between
//! nodes), for every light, the slice's flux per pixel of line length is
//! S = (E r K) Q, with the light and view directions taken at the slice's
//! own point: E the light's
//! irradiance, Q the φ-integral of [`super::response`], and
//! K = |n_s·J m| / |T × V|, where J is
//! the projection's Jacobian at the point, n_s the line's screen normal and
//! m = T × V / |T × V|, so that the projected width of a strip r dφ is
//! r K (N·V) dφ for every φ. The slice is drawn as the band between its
//! two bound lines on screen (a 3D line projects to a line): its specular
//! flux spread across the band as the φ-integral finds it, each cell's
//! share at that cell's first moment ([`super::band::Density`]), its
//! diffuse flux and its coverage r K ∫(N·V)⁺ dφ evenly, and each split
//! over pixels by exact area ([`super::band::splat_band`]): a line piece
//! of screen length ℓ inside a pixel adds S ℓ to it, integrated across the
//! band. Against a brute-force integral over the fillet surface
//! ([`super::brute`]) the per-pixel RMSE is 0.22–0.52%.
//!
//! Visibility comes from the face pass's sample buffers, not a depth bias:
//! at the slice point's nearest sample, the fillet is hidden only when the
//! sample sees a surface that is neither of the edge's own faces nor
//! coplanar with them (seen from their front) and lies nearer than the
//! point. The light's visibility is a shadow ray from the fillet point
//! facing it. Fillets are trimmed at vertices where other fillets meet, by
//! the other fillet's tangent length r' tan(θ'/2) / sin(angle); where the
//! corner is a rolling ball's ([`super::corner`]), they end where its
//! patch begins instead, and the patch is drawn.

use std::cell::Cell;

use glam::DVec3;
use rayon::prelude::*;

use super::band::{splat_band, within_one_pixel, BandScratch, Density};
use super::cutaway::CutAway;
use super::response::facing_measure;
use crate::render::bvh::Bvh;
use crate::render::face::FaceBuffers;
use crate::render::scene::{Light, Scene, WorldEdge};
use crate::shade::principled::Prepared;

/// Widest slice on screen, in pixels, and in φ, in radians. A slice is
/// the unit of visibility (one face-pass sample is 0.25 px across), of
/// the projection factor K and of the irradiance; its cells place its
/// flux. The angle matters at a sub-pixel fillet, where 0.2 px of screen
/// can be half its sweep.
const SLICE_PX: f64 = 0.2;
const SLICE_RAD: f64 = 0.2;
/// Cells per slice, over which the splat spreads the slice's specular flux
/// as the φ-integral finds it (each cell's share at its own first moment;
/// at most [`super::band::MOST_CELLS`]). Against the brute force, with
/// one band and visibility per slice, two cells placed a sharp highlight
/// as well as four (sub-pixel box RMSE 0.56% and 0.55%) and one cell (the
/// slice's own moment) did not (0.81%); as drawn now, 0.49%.
const CELLS: usize = 2;
/// The fillet's light is computed at nodes along the edge, and the splat
/// steps between interpolate it linearly: nodes at most LIGHT_PX apart on
/// screen, and close enough that each light's half vector, relative to the
/// shading sweep (which turns along the edge beside a smooth-shaded face),
/// turns by at most LOBE_STEP × the lobe's width (α) from one node to the
/// next; where a shadow boundary moves across the fillet, its lit part
/// moves by at most as much.
const LIGHT_PX: f64 = 8.0;
const LOBE_STEP: f64 = 0.05;
/// Light nodes per texel that an edge of a textured material runs across,
/// so that the steps' linear interpolation between nodes follows the
/// texture (bilinear between texel centres) along the fillet.
const TEXEL_NODES: f64 = 4.0;
/// Longest step along a line, in pixels.
const STEP_PX: f64 = 0.5;
/// Edges meeting at a vertex within this angle of a straight line continue
/// each other: no trim.
const COLLINEAR_COS: f64 = 0.94;
/// Two fillets that are all a vertex holds continue each other at turns up
/// to 60° (cos 0.5): a tessellated round edge whose seams are no features
/// (a 16-sided cylinder's rims turn by 22.5°, a glyph's outline where its
/// wall is smooth-shaded by more). They are mitred, as the Bevel modifier
/// joins them, not cut back by each other's width, which left a gap of
/// about 5 r at every vertex of a 22.5° rim.
const SOLE_CONTINUATION_COS: f64 = 0.5;

/// The edge that continues edge `i`'s end `end` when the two are all that
/// vertex holds ([`SOLE_CONTINUATION_COS`]): the other end's id, and that
/// edge's direction away from the vertex.
fn sole_continuation(
    edges: &[WorldEdge],
    by_vertex: &EndsByVertex,
    i: usize,
    end: usize,
) -> Option<(u32, DVec3)> {
    let (lo, hi) = by_vertex.run_of[2 * i + end];
    if hi - lo != 2 {
        return None;
    }
    let e = &edges[i];
    let (p, other_end) = if end == 0 { (e.p0, e.p1) } else { (e.p1, e.p0) };
    let id = by_vertex.ends[lo as usize..hi as usize]
        .iter()
        .copied()
        .find(|&id| id as usize / 2 != i)?;
    let f = &edges[id as usize / 2];
    let far = if id % 2 == 0 { f.p1 } else { f.p0 };
    let d_out = (p - other_end).try_normalize()?;
    let d_on = (far - p).try_normalize()?;
    (d_out.dot(d_on) > SOLE_CONTINUATION_COS).then_some((id, d_on))
}

/// The edge pass's outputs.
pub struct EdgeBuffers {
    /// The fillets' specular reflection: the edge layer.
    pub radiance: Vec<[f32; 3]>,
    /// The fillets' diffuse reflection, which only the composite shows
    /// (it is about what the faces beside them send; the Cycles edge
    /// reference renders the specular lobe alone).
    pub diffuse: Vec<[f32; 3]>,
    /// The fillets' own pixel coverage.
    pub coverage: Vec<f32>,
    /// The coverage of the face strips the fillets replace (r tan(θ/2)
    /// wide on each face): what the composite takes out of the face
    /// layer. Equal to `coverage` except along silhouettes, where the
    /// visible arc is narrower than the strip of the face still in view.
    pub cut: Vec<f32>,
    /// The id of the edge covering most of each pixel (0 for none).
    pub edge_id: Vec<u32>,
    /// Edges drawn (some part in view).
    pub drawn: usize,
    /// Corner patches drawn (some part in view).
    pub corners: usize,
}

/// The light of one slice at one point along an edge (an edge's slices'
/// lights are one vector, allocated once per point).
#[derive(Clone, Copy, Default)]
struct SliceLight {
    specular: [f64; 3],
    diffuse: [f64; 3],
    /// Grey specular flux in each of the slice's CELLS equal cells of φ,
    /// and its first moment in each (in fractions of the cell from its
    /// φ-start): where in the slice the highlight sits.
    cells: [f64; CELLS],
    cell_moments: [f64; CELLS],
    /// The slice material's emitted radiance (lit or not), which its pixel
    /// coverage premultiplies.
    emission: [f64; 3],
    /// The slice's centre point and projection factor K there (where the
    /// slice was needed and lit), which a splat step at the node's own
    /// parameter reuses.
    frame: Option<(DVec3, f64)>,
}

/// This edge's splats, merged per pixel within one splat step.
pub(super) struct EdgeSplats {
    pub(super) splats: Vec<Splat>,
    step_start: usize,
}

impl EdgeSplats {
    /// Empty, and unallocated until the first splat: most edges of a large
    /// assembly are culled or hidden and draw none (at 1M triangles, 334k
    /// of 586k), and a capacity reserved for each cost its 576 bytes and
    /// their page faults (the edge pass took 1.1× as long).
    pub(super) fn new() -> Self {
        EdgeSplats {
            splats: Vec::new(),
            step_start: 0,
        }
    }

    /// Begin a step: later adds merge only with this step's splats.
    pub(super) fn begin_step(&mut self) {
        self.step_start = self.splats.len();
    }

    pub(super) fn add(
        &mut self,
        pixel: u32,
        rgb: [f64; 3],
        diffuse: [f64; 3],
        area: f64,
        cut: f64,
    ) {
        let current = &mut self.splats[self.step_start..];
        if let Some(s) = current.iter_mut().rev().find(|s| s.pixel == pixel) {
            for c in 0..3 {
                s.rgb[c] += rgb[c] as f32;
                s.diffuse[c] += diffuse[c] as f32;
            }
            s.area += area as f32;
            s.cut += cut as f32;
            return;
        }
        self.splats.push(Splat {
            pixel,
            rgb: rgb.map(|v| v as f32),
            diffuse: diffuse.map(|v| v as f32),
            area: area as f32,
            cut: cut as f32,
        });
    }
}

/// An emitting corner patch's own light: its emitted radiance times the
/// pixel coverage of each splat, premultiplied as the reflected light is
/// (the Cycles edge reference keeps the fillet material's emission); a
/// textured one is the patch's material's, at its vertex
/// ([`super::corner::corner_material`]). A fillet's is added per slice
/// ([`SliceLight::emission`]).
fn glow(splats: &mut [Splat], emission: [f64; 3]) {
    if emission == [0.0; 3] {
        return;
    }
    for s in splats {
        for c in 0..3 {
            s.rgb[c] += (emission[c] * s.area as f64) as f32;
        }
    }
}

/// One pixel's share of one edge.
#[derive(Clone, Copy, Default)]
pub(super) struct Splat {
    pixel: u32,
    /// Specular flux.
    rgb: [f32; 3],
    diffuse: [f32; 3],
    area: f32,
    /// Coverage of the face strips the fillet replaces.
    cut: f32,
}

/// Every edge end (its id 2 × edge + end, end 0 at P0 and 1 at P1)
/// under its vertex: the ends sorted so that the ends at one vertex are
/// one run, and those runs.
pub struct EndsByVertex {
    /// End ids, by vertex, then by id.
    pub ends: Vec<u32>,
    /// Per end id, the range of its vertex's run in `ends`.
    pub run_of: Vec<(u32, u32)>,
    /// Every vertex's run, in order.
    pub runs: Vec<(u32, u32)>,
}

/// The edge ends gathered by vertex. Vertices are keyed on a grid of 1e-6
/// of the scene's size (sort, not a hash map: 1.2M ends at 1M triangles).
/// The grid keys, less their least value on each axis, are packed with the
/// end id into one 128-bit integer when they fit (a scene's vertices span
/// about 1e6 steps of the grid, 20 bits an axis), so the sort compares
/// single integers; the order is the same as sorting (x, y, z, id).
pub fn ends_by_vertex(edges: &[WorldEdge], extent: f64) -> EndsByVertex {
    let s = 1e6 / extent;
    let q = |p: DVec3| {
        [
            (p.x * s).round() as i64,
            (p.y * s).round() as i64,
            (p.z * s).round() as i64,
        ]
    };
    let end_point = |id: usize| {
        let e = &edges[id / 2];
        if id % 2 == 0 {
            e.p0
        } else {
            e.p1
        }
    };
    let count = 2 * edges.len();
    let (lo, hi) = (0..count)
        .into_par_iter()
        .map(|id| {
            let k = q(end_point(id));
            (k, k)
        })
        .reduce(
            || ([i64::MAX; 3], [i64::MIN; 3]),
            |(alo, ahi), (blo, bhi)| {
                (
                    std::array::from_fn(|a| alo[a].min(blo[a])),
                    std::array::from_fn(|a| ahi[a].max(bhi[a])),
                )
            },
        );
    let bits: [u32; 3] = std::array::from_fn(|a| {
        128 - ((hi[a] as i128 - lo[a] as i128).max(0) as u128).leading_zeros()
    });
    if bits.iter().sum::<u32>() <= 96 {
        let pack = |id: usize| {
            let k = q(end_point(id));
            let offset = |a: usize| (k[a] as i128 - lo[a] as i128) as u128;
            let key = (offset(0) << (bits[1] + bits[2])) | (offset(1) << bits[2]) | offset(2);
            (key << 32) | id as u128
        };
        let mut packed: Vec<u128> = (0..count).into_par_iter().map(pack).collect();
        packed.par_sort_unstable();
        let ends = packed.par_iter().map(|&v| v as u32).collect();
        gather_runs(ends, |i, j| packed[i] >> 32 == packed[j] >> 32)
    } else {
        // Keys too far apart to pack (an extent far smaller than the
        // geometry): sort them whole.
        let mut keyed: Vec<([i64; 3], u32)> = (0..count)
            .into_par_iter()
            .map(|id| (q(end_point(id)), id as u32))
            .collect();
        keyed.par_sort_unstable();
        let ends = keyed.par_iter().map(|&(_, id)| id).collect();
        gather_runs(ends, |i, j| keyed[i].0 == keyed[j].0)
    }
}

/// The runs of `ends` (sorted by vertex) whose neighbours `same_vertex`
/// joins, and each end's run.
fn gather_runs(ends: Vec<u32>, same_vertex: impl Fn(usize, usize) -> bool) -> EndsByVertex {
    let mut runs = Vec::new();
    let mut run_of = vec![(0u32, 0u32); ends.len()];
    let mut start = 0;
    while start < ends.len() {
        let mut stop = start + 1;
        while stop < ends.len() && same_vertex(start, stop) {
            stop += 1;
        }
        let run = (start as u32, stop as u32);
        runs.push(run);
        for &id in &ends[start..stop] {
            run_of[id as usize] = run;
        }
        start = stop;
    }
    EndsByVertex { ends, run_of, runs }
}

/// How far each edge's fillet is cut back from [P0, P1] (world units),
/// where other fillets meet it at a vertex: the longest r' tan(θ'/2) /
/// sin(angle) of the non-collinear edges there, at most half the edge.
pub fn trims(edges: &[WorldEdge], extent: f64) -> Vec<[f64; 2]> {
    trims_at(edges, &ends_by_vertex(edges, extent))
}

/// [`trims`], from the edge ends already gathered by vertex.
fn trims_at(edges: &[WorldEdge], by_vertex: &EndsByVertex) -> Vec<[f64; 2]> {
    let EndsByVertex { ends, run_of, .. } = by_vertex;
    edges
        .par_iter()
        .enumerate()
        .map(|(i, e)| {
            let len = (e.p1 - e.p0).length();
            let mut out = [0.0; 2];
            for (end, (p, other_end)) in [(e.p0, e.p1), (e.p1, e.p0)].into_iter().enumerate() {
                let dir = (other_end - p) / len.max(1e-300);
                let (lo, hi) = run_of[2 * i + end];
                let mitred = sole_continuation(edges, by_vertex, i, end).map(|(id, _)| id);
                for &id in &ends[lo as usize..hi as usize] {
                    let (j, jend) = (id as usize / 2, id % 2);
                    if j == i || mitred == Some(id) {
                        continue;
                    }
                    let f = &edges[j];
                    let far = if jend == 0 { f.p1 } else { f.p0 };
                    let Some(d) = (far - p).try_normalize() else {
                        continue;
                    };
                    let c = dir.dot(d);
                    if c.abs() > COLLINEAR_COS {
                        continue;
                    }
                    let half = 0.5 * (f.phi[1] - f.phi[0]);
                    let t = f.radius * half.tan() / (1.0 - c * c).sqrt();
                    out[end] = f64::max(out[end], t);
                }
                out[end] = out[end].min(0.5 * len);
            }
            out
        })
        .collect()
}

/// Where a fillet meets the one that continues it at a vertex: the normal
/// m of the mitre plane through the vertex, pointing out of the edge, per
/// end (P0, P1). An end that is cut back (`trims`, another fillet or a
/// corner patch there) or that no edge continues, or more than one, has
/// none: an edge continues it within `COLLINEAR_COS` of a straight line,
/// or within `SOLE_CONTINUATION_COS` when the two are all the vertex
/// holds (`sole_continuation`). A tessellated curved edge (a hole's rim, a glyph's outline) is a
/// run of short straight fillets turning by a few degrees at each vertex;
/// each cut square to its own edge, they left a wedge uncovered on the
/// outer side of the turn and covered one twice on the inner side. Cut on
/// the plane that bisects the turn, m = (d_out + d_on) / |d_out + d_on|
/// with d_out the edge's direction out through the vertex and d_on the
/// next edge's away from it, the two meet along it, as the Bevel
/// modifier's mitres do; the points X of the fillet and of its face strips
/// kept are those with (X − V)·m ≤ 0.
pub fn mitres_at(
    edges: &[WorldEdge],
    by_vertex: &EndsByVertex,
    trims: &[[f64; 2]],
) -> Vec<[Option<Mitre>; 2]> {
    let EndsByVertex { ends, run_of, .. } = by_vertex;
    edges
        .par_iter()
        .enumerate()
        .map(|(i, e)| {
            let mut out = [None; 2];
            for (end, (p, other_end)) in [(e.p0, e.p1), (e.p1, e.p0)].into_iter().enumerate() {
                let Some(d_out) = (p - other_end).try_normalize() else {
                    continue;
                };
                if trims[i][end] > 0.0 {
                    continue;
                }
                let (lo, hi) = run_of[2 * i + end];
                let mut continuing = ends[lo as usize..hi as usize].iter().filter_map(|&id| {
                    let (j, jend) = (id as usize / 2, id % 2);
                    let f = &edges[j];
                    let far = if jend == 0 { f.p1 } else { f.p0 };
                    let d_on = (far - p).try_normalize()?;
                    (j != i && d_out.dot(d_on) > COLLINEAR_COS).then_some((d_on, f.faces))
                });
                let next = match (continuing.next(), continuing.next()) {
                    (Some(one), None) => Some(one),
                    (None, _) => sole_continuation(edges, by_vertex, i, end)
                        .map(|(id, d_on)| (d_on, edges[id as usize / 2].faces)),
                    _ => None,
                };
                if let Some((d_on, next_faces)) = next {
                    out[end] = (d_out + d_on)
                        .try_normalize()
                        .map(|normal| Mitre { normal, next_faces });
                }
            }
            out
        })
        .collect()
}

/// A mitred end of a fillet ([`mitres_at`]).
#[derive(Clone, Copy, Debug)]
pub struct Mitre {
    /// The mitre plane's unit normal, out of the edge; the plane passes
    /// through the end's vertex.
    pub normal: DVec3,
    /// The continuing edge's two faces.
    pub next_faces: [u32; 2],
}

/// Pieces of the screen segment a→b inside each pixel: (pixel, length).
///
/// The segment's parameters where it crosses pixel lines (integers
/// strictly between its ends' coordinates) come in increasing order along
/// each axis, so the pieces' ends are the merge of the two runs and of
/// the end t = 1: no sort, no buffer.
pub(crate) fn clip_to_pixels(
    a: [f64; 2],
    b: [f64; 2],
    width: usize,
    height: usize,
    out: &mut Vec<(u32, f64)>,
) {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
    if len <= 0.0 || !len.is_finite() {
        return; // no length, or a point at infinity: nothing in any pixel
    }
    // The crossings of one axis in increasing t: the integers k with
    // lo < k < hi, upwards where the segment runs up that axis, downwards
    // where it runs down; `next` is the coming one's t (∞ when none is left).
    // Only the lines 0..=size bound pieces inside the frame, so the others
    // are skipped: a segment reaching far off screen (a point just in front
    // of the near plane) costs no more than one across the frame.
    struct Crossings {
        k: f64,
        last: f64,
        step: f64,
        origin: f64,
        slope: f64,
        next: f64,
    }
    impl Crossings {
        fn new(a: f64, d: f64, b: f64, size: usize) -> Crossings {
            let (lo, hi) = (a.min(b), a.max(b));
            let (first, last) = (
                (lo.floor() + 1.0).max(0.0),
                (hi.ceil() - 1.0).min(size as f64),
            );
            let (k, last, step) = if d > 0.0 {
                (first, last, 1.0)
            } else {
                (last, first, -1.0)
            };
            let mut c = Crossings {
                k,
                last,
                step,
                origin: a,
                slope: d,
                next: f64::INFINITY,
            };
            if d != 0.0 {
                c.set_next();
            }
            c
        }
        fn set_next(&mut self) {
            let remaining = if self.step > 0.0 {
                self.k <= self.last
            } else {
                self.k >= self.last
            };
            self.next = if remaining {
                (self.k - self.origin) / self.slope
            } else {
                f64::INFINITY
            };
        }
        fn advance(&mut self) {
            self.k += self.step;
            self.set_next();
        }
    }
    let mut runs = [
        Crossings::new(a[0], d[0], b[0], width),
        Crossings::new(a[1], d[1], b[1], height),
    ];
    let mut end_pending = true;
    let mut t0 = 0.0;
    loop {
        // The smallest of the two runs' next crossings and the end t = 1.
        let end = if end_pending { 1.0 } else { f64::INFINITY };
        let axis = usize::from(runs[1].next < runs[0].next);
        let t1 = runs[axis].next.min(end);
        if !t1.is_finite() {
            break;
        }
        if runs[axis].next < end {
            runs[axis].advance();
        } else {
            end_pending = false;
        }
        if t1 > t0 {
            let tm = 0.5 * (t0 + t1);
            let (x, y) = (a[0] + d[0] * tm, a[1] + d[1] * tm);
            if x >= 0.0 && y >= 0.0 && x < width as f64 && y < height as f64 {
                out.push(((y as usize * width + x as usize) as u32, (t1 - t0) * len));
            }
        }
        t0 = t0.max(t1);
    }
}

/// Edge `e`'s own two faces for [`hidden_behind`]: (triangle id, plane
/// normal), face A's normal U and face B's N(φ1).
fn own_faces(e: &WorldEdge) -> [(u32, DVec3); 2] {
    [(e.faces[0], e.u), (e.faces[1], face_b_normal(e))]
}

/// No triangle judged yet, for [`hidden_behind`].
pub(super) const NOT_SEEN: (u32, bool) = (u32::MAX, false);

/// What hides a point of a blend (screen position and camera depth `at`)
/// in the face pass's buffers, beside its own faces `own` (triangle id,
/// plane normal; every plane passes through `anchor`): `None` where it is
/// visible, else the triangle in front of it (`u32::MAX` outside the
/// frame), for [`super::cutaway::CutAway::seen_past_cut`]. The blend is
/// hidden only when the nearest sample sees a surface that is neither of
/// them nor coplanar with one (seen from its front) nor one of the
/// triangles `beside` (which the bevel cuts away there too) and lies
/// nearer than the point. `last` remembers the last triangle whose
/// coplanarity with the own faces was judged, and the verdict (start it
/// at [`NOT_SEEN`]): the points of one blend, a fraction of a face sample
/// apart, mostly meet the same triangle. The answer is the same whatever
/// `last` holds from earlier calls with the same `own` and `anchor`.
pub(super) fn hidden_behind(
    scene: &Scene,
    faces: &FaceBuffers,
    own: &[(u32, DVec3)],
    beside: &[u32],
    anchor: DVec3,
    at: (f64, f64, f64),
    last: &Cell<(u32, bool)>,
) -> Option<u32> {
    let (sx, sy, depth) = at;
    if sx < 0.0 || sy < 0.0 || sx >= faces.width as f64 || sy >= faces.height as f64 {
        return Some(u32::MAX);
    }
    let (tri, seen) = faces.nearest_sample(sx as usize, sy as usize, sx, sy);
    if tri == u32::MAX || own.iter().any(|&(t, _)| t == tri) || beside.contains(&tri) {
        return None;
    }
    let seen = seen as f64;
    if seen >= depth * (1.0 - 1e-6) {
        return None;
    }
    let (last_tri, last_coplanar) = last.get();
    let coplanar = if last_tri == tri {
        last_coplanar
    } else {
        // A surface coplanar with an own face, seen from its front, is the
        // blend's own neighbourhood (a face split into several triangles).
        let p = scene.positions[scene.triangles[tri as usize][0] as usize].as_dvec3();
        let view = scene.camera.view_direction(p);
        let coplanar = own
            .iter()
            .any(|&(_, normal)| scene.in_plane(tri, normal, anchor) && normal.dot(view) > 0.0);
        last.set((tri, coplanar));
        coplanar
    };
    (!coplanar).then_some(tri)
}

/// K = |n_s·J m| / |T × V| at world point `x` for edge direction `t_dir`
/// and view direction `v` (m = T × V / |T × V|, n_s the unit screen
/// normal of the projected edge): the projected width of a fillet strip
/// r dφ is r K (N·V) dφ. `None` where the edge points at the viewer.
fn projection_factor(
    cam: &crate::render::scene::Camera,
    x: DVec3,
    t_dir: DVec3,
    v: DVec3,
) -> Option<f64> {
    let txv = t_dir.cross(v);
    let txv_len = txv.length();
    if txv_len < 1e-9 {
        return None;
    }
    let c = cam.to_camera(x);
    let jt = cam.project_vector(c, t_dir);
    let jt_len = (jt[0] * jt[0] + jt[1] * jt[1]).sqrt();
    if jt_len <= 0.0 {
        return None;
    }
    let n_s = [-jt[1] / jt_len, jt[0] / jt_len];
    let jm = cam.project_vector(c, txv / txv_len);
    Some((n_s[0] * jm[0] + n_s[1] * jm[1]).abs() / txv_len)
}

pub(super) fn face_b_normal(e: &WorldEdge) -> DVec3 {
    let th = e.phi[1] - e.phi[0];
    th.cos() * e.u + th.sin() * e.w
}

/// Shadow boundaries found between two light nodes of an edge, at most
/// (`draw_edge`).
const MAX_BOUNDARIES: usize = 4;

/// Light `i`'s reach of a section as two bits (of the first 32 lights):
/// whether it reaches any of it, and whether it reaches the lobe's peak.
/// The light's flux steps where either changes: as a shadow boundary
/// crosses the peak, and as the last lit part goes.
fn reach_bits(i: usize, ranges: &super::lit::LitRanges) -> u64 {
    let bit = 2 * (i % 32);
    (u64::from(!ranges.is_empty()) << bit) | (u64::from(ranges.peak_lit()) << (bit + 1))
}

/// One splat step of an edge: where along it, its view, its middle in
/// camera space, the line's screen normal, and where its cells' visibility
/// begins in [`DrawScratch::seen`].
struct Step {
    t: f64,
    /// The first and the last step: their outer ends may be mitred.
    at_end: [bool; 2],
    view: DVec3,
    c_mid: DVec3,
    n_s: [f64; 2],
    first: usize,
}

/// The buffers [`draw_edge`] fills for each edge, kept by a worker from
/// edge to edge (each is cleared or overwritten before use), so that an
/// edge allocates only the splats it returns.
#[derive(Default)]
pub(super) struct DrawScratch<'a> {
    cell_bounds: Vec<f64>,
    half_cells: Vec<(f64, f64)>,
    /// The cell bounds mapped onto the shading sweep.
    mapped: Vec<f64>,
    steps: Vec<Step>,
    seen: Vec<bool>,
    need: Vec<bool>,
    /// Per node, its slices' light (`slices` each), and whether it was
    /// computed.
    node_light: Vec<SliceLight>,
    node_lit: Vec<bool>,
    /// Per node, its parameter t along the edge; and the nodes in order
    /// of t.
    node_ts: Vec<f64>,
    node_order: Vec<u32>,
    /// Per uniform node, the lights that reach it (`reach_bits`), and
    /// each light's lit part of the section (one per light).
    node_reached: Vec<u64>,
    node_ranges: Vec<super::lit::LitRanges>,
    /// The slices a node added about a shadow boundary needs.
    span_need: Vec<bool>,
    bound_ends: Vec<Option<Option<super::band::Line>>>,
    band: BandScratch,
    cuts: Vec<f64>,
    responses: Vec<super::response::SliceResponse>,
    /// The lights that reach the fillet at a node, each with a range of
    /// the normal angle that it reaches.
    lit: Vec<(&'a Light, [f64; 2])>,
}

/// Draw one edge: its splats, in a deterministic order. Its fillet is cut
/// back by `trim` at P0 and P1 (world units), or ends on `mitre`'s plane.
fn draw_edge<'a>(
    scene: &'a Scene,
    occluders: &CutAway,
    faces: &FaceBuffers,
    prepared: &[Prepared],
    e: &WorldEdge,
    (trim, mitre): ([f64; 2], [Option<Mitre>; 2]),
    scratch: &mut DrawScratch<'a>,
) -> Vec<Splat> {
    let DrawScratch {
        cell_bounds,
        half_cells,
        mapped,
        steps: step_list,
        seen,
        need,
        node_light,
        node_lit,
        node_ts,
        node_order,
        node_reached,
        node_ranges,
        span_need,
        bound_ends,
        band,
        cuts,
        responses,
        lit,
    } = scratch;
    let cam = &scene.camera;
    // Whether the fillet point at screen (sx, sy) and camera depth `depth`
    // is visible in the face pass's buffers (its own faces found once).
    let (own, last_judged) = (own_faces(e), Cell::new(NOT_SEEN));
    // Near a mitred end, the continuing fillet's faces are cut away by its
    // own fillet: within twice the fillet's reach from the sharp edge of
    // the vertex they hide no point of this one (at a turn, the fillet's
    // last points lie behind the next edge's face, which the real bevel
    // has rounded off).
    let beside = mitre.map(|m| m.map(|m| m.next_faces));
    let reach = 2.0 * (e.radius / (0.5 * (e.phi[1] - e.phi[0])).cos().max(1e-6) + e.radius);
    // (In units of t: the edge's length.)
    let reach = reach / (e.p1 - e.p0).length().max(1e-300);
    let visible = |sx: f64, sy: f64, depth: f64, t: f64| {
        let near = |end: usize| {
            let from_end = if end == 0 { t } else { 1.0 - t };
            beside[end].filter(|_| from_end <= reach)
        };
        let none = [u32::MAX; 2];
        let (a, b) = (near(0).unwrap_or(none), near(1).unwrap_or(none));
        let ids = [a[0], a[1], b[0], b[1]];
        let at = (sx, sy, depth);
        hidden_behind(scene, faces, &own, &ids, e.p0, at, &last_judged)
            .is_none_or(|tri| occluders.seen_past_cut(scene, tri, at, &e.faces))
    };
    let mut out = EdgeSplats::new();
    let axis = e.p1 - e.p0;
    let len = axis.length();
    if len <= 0.0 || e.radius <= 0.0 {
        return out.splats;
    }
    let t_dir = axis / len;
    let (t_lo, t_hi) = (trim[0] / len, 1.0 - trim[1] / len);
    if t_hi <= t_lo {
        return out.splats;
    }
    let (phi0, phi1) = (e.phi[0], e.phi[1]);
    let half = 0.5 * (phi1 - phi0);
    let normal = |phi: f64| {
        let (sin, cos) = super::trig::sin_cos(phi);
        cos * e.u + sin * e.w
    };
    let bis = normal(phi0 + half);
    let sign = if e.concave { -1.0 } else { 1.0 };
    let centre_offset = -sign * bis * (e.radius / half.cos().max(1e-6));
    // The fillet point at normal n and edge parameter t.
    let base = |t: f64| e.p0 + axis * t + centre_offset;
    let at = |n: DVec3, t: f64| base(t) + sign * e.radius * n;
    let point = |phi: f64, t: f64| at(normal(phi), t);
    // Clip the t range to the part in front of the near plane.
    let (c0, c1) = (
        cam.to_camera(point(phi0 + half, t_lo)),
        cam.to_camera(point(phi0 + half, t_hi)),
    );
    let near = cam.znear;
    if c0.z < near && c1.z < near {
        return out.splats;
    }
    let (mut ta, mut tb) = (t_lo, t_hi);
    if c0.z < near {
        ta = t_lo + (t_hi - t_lo) * (near - c0.z) / (c1.z - c0.z);
    }
    if c1.z < near {
        tb = t_lo + (t_hi - t_lo) * (near - c0.z) / (c1.z - c0.z);
    }
    let (Some(s0), Some(s1)) = (
        cam.project(point(phi0 + half, ta)),
        cam.project(point(phi0 + half, tb)),
    ) else {
        return out.splats;
    };
    let screen_len = ((s1.0 - s0.0).powi(2) + (s1.1 - s0.1).powi(2)).sqrt();
    // Cull lines wholly off screen (with a margin of the fillet's size).
    let r_px = e.radius * cam.scale() / s0.2.min(s1.2).max(near);
    let r_px = match cam.projection {
        crate::render::scene::Projection::Orthographic { .. } => e.radius * cam.scale(),
        _ => r_px,
    };
    let margin = 2.0 * r_px + 2.0;
    let (w, h) = (cam.width as f64, cam.height as f64);
    if s0.0.max(s1.0) < -margin
        || s0.1.max(s1.1) < -margin
        || s0.0.min(s1.0) > w + margin
        || s0.1.min(s1.1) > h + margin
    {
        return out.splats;
    }
    let steps = ((screen_len / STEP_PX).ceil() as usize).clamp(1, 1 << 16);
    let slices = ((r_px * (phi1 - phi0) / SLICE_PX).ceil() as usize)
        .max(((phi1 - phi0) / SLICE_RAD).ceil() as usize)
        .clamp(1, 256);
    // The slices' cells, for where the flux sits in each: slice s's bounds
    // are cell bounds s × CELLS and (s + 1) × CELLS.
    cell_bounds.clear();
    cell_bounds.extend(
        (0..=slices * CELLS).map(|i| phi0 + (phi1 - phi0) * i as f64 / (slices * CELLS) as f64),
    );
    let cell_bounds = &*cell_bounds;
    // The sines and cosines of φ at every half cell, shared by every step:
    // cell bound i at 2i, cell centre c at 2c + 1, slice centre s at
    // (2s + 1) × CELLS.
    half_cells.clear();
    half_cells.extend(
        super::trig::sin_cos_steps(phi0, 0.5 * (phi1 - phi0) / (slices * CELLS) as f64)
            .take(2 * slices * CELLS + 1),
    );
    let half_cells = &*half_cells;
    let normal_at = |j: usize| {
        let (sin, cos) = half_cells[j];
        cos * e.u + sin * e.w
    };
    let centre_normal = |s: usize| normal_at((2 * s + 1) * CELLS);
    let cell_normal = |c: usize| normal_at(2 * c + 1);
    // At cell bound i, N(φ) and M(φ) = sin φ U − cos φ W, the antiderivative
    // of N(φ): a slice that faces the viewer at both bounds (so throughout,
    // being shorter than π) has ∫ N·V dφ = V·(M(hi) − M(lo)).
    let bound_frame = |i: usize| {
        let (sin, cos) = half_cells[2 * i];
        (cos * e.u + sin * e.w, sin * e.u - cos * e.w)
    };
    let facing_width = |s: usize, v: DVec3| {
        let (lo, hi) = (s * CELLS, (s + 1) * CELLS);
        let ((n0, m0), (n1, m1)) = (bound_frame(lo), bound_frame(hi));
        if n0.dot(v) >= 0.0 && n1.dot(v) >= 0.0 {
            v.dot(m1 - m0).max(0.0)
        } else {
            facing_measure(e.u, e.w, cell_bounds[lo], cell_bounds[hi], v)
        }
    };
    let material = &prepared[e.material as usize];
    // A textured material: the fillet's material is read at each light
    // node, per slice (`Scene::side_material_at`, below), and the nodes
    // lie close enough to follow its texels (TEXEL_NODES a texel).
    let textured = e
        .textured_material
        .map(|m| (m, &prepared[m as usize], &scene.materials[m as usize]));
    let texture_gaps = textured.map_or(0, |(m, _, _)| {
        (TEXEL_NODES * scene.texels_along(e, m)).ceil() as usize
    });
    let dt = (tb - ta) / steps as f64;
    // The mitred ends ([`mitres_at`]), where the line was not clipped at
    // the near plane: the line of points offset by `off` from the sharp
    // edge runs from its meeting with the mitre plane at P0 to its meeting
    // with the one at P1 (past the vertex on the outer side of a turn,
    // short of it on the inner side), or from ta to tb at a square end.
    let mitre_plane = [
        mitre[0].filter(|_| ta == t_lo).map(|m| (e.p0, m.normal)),
        mitre[1].filter(|_| tb == t_hi).map(|m| (e.p1, m.normal)),
    ];
    let mitred = |end: usize, square: f64, off: DVec3| match mitre_plane[end] {
        Some((v, m)) if axis.dot(m).abs() > 1e-9 * len => (v - e.p0 - off).dot(m) / axis.dot(m),
        _ => square,
    };
    // A step's span of t for the line of points offset by `off`: its own
    // [t − dt/2, t + dt/2] within the line's run, the first and last steps
    // reaching to the run's ends. A step wholly past a mitre plane spans
    // one point (where a band's other line still runs, the band is a
    // triangle: the mitre's cut across the slice).
    let span = |st: &Step, off: DVec3| {
        let (t0, t1) = (st.t - 0.5 * dt, st.t + 0.5 * dt);
        let (run0, run1) = (mitred(0, ta, off), mitred(1, tb, off));
        let start = if st.at_end[0] { run0 } else { t0.max(run0) };
        let end = if st.at_end[1] { run1 } else { t1.min(run1) };
        if end > start {
            (start, end)
        } else {
            let at = start.clamp(t0, t1);
            (at, at)
        }
    };
    let eps = 1e-6 * scene.extent;
    // The fillet's light at parameter t, for the slices marked in `need`:
    // per slice, specular and diffuse flux per pixel of line length
    // (without the factor r), and where in the slice the specular flux
    // sits. Lights are tested for shadow once per call, across the
    // section at its ends and the lobe's peak, and between them where a
    // shadow boundary crosses it (`super::lit`). Each slice takes the light's
    // irradiance at its own point, and the integrand the light and view
    // directions at each of its own points (near a rim light L ≈ −V the
    // half vector turns fast across the fillet, so directions shared by
    // the whole fillet misplace the highlight).
    let sweep = super::integral::Sweep {
        u: e.u,
        w: e.w,
        phi: [phi0, phi1],
    };
    // Where across the section at t light `light` reaches the fillet:
    // the part facing both it and the viewer, less what is in shadow (a
    // shadow boundary may cross the section, `super::lit`).
    // With `bisect` false, from the probes alone: whether it reaches any
    // of the section, and the lobe's peak (`super::lit::probe_reach`).
    let light_reach = |light: &Light, t: f64, bisect: bool| {
        let none = super::lit::LitRanges::default();
        let mid = point(phi0 + half, t);
        let view = cam.view_direction(mid);
        let Some(inc) = light.incident(mid) else {
            return none;
        };
        let Some((a, b)) = super::integral::visible_range(&sweep, inc.to_light, view) else {
            return none;
        };
        let hv = (inc.to_light + view).normalize();
        let phi_h = super::trig::atan2(hv.dot(e.w), hv.dot(e.u));
        let c = 0.5 * (a + b);
        let phi_h = phi_h + std::f64::consts::TAU * ((c - phi_h) / std::f64::consts::TAU).round();
        let reaches = |phi: f64| occluders.fillet_lit(e, point(phi, t), normal(phi), light, eps);
        if bisect {
            super::lit::lit_ranges(a, b, phi_h, reaches)
        } else {
            super::lit::probe_reach(a, b, phi_h, reaches)
        }
    };
    // Which lights reach the section at t (`reach_bits`): where two nodes
    // differ, a shadow boundary crosses the fillet between them.
    let reached_by = |t: f64| {
        scene
            .lights
            .iter()
            .enumerate()
            .fold(0u64, |bits, (i, light)| {
                bits | reach_bits(i, &light_reach(light, t, false))
            })
    };
    // Returns which lights reach the section (as `reached_by`), and
    // appends each light's lit part to `ranges_out` if given.
    // A textured fillet's material per slice at the node being lit (kept
    // from node to node, not allocated for each).
    let mut slice_materials: Vec<Prepared> = Vec::new();
    let mut slice_emission: Vec<[f64; 3]> = Vec::new();
    let emission = scene.materials[e.material as usize].emission;
    let mut lighting_at = |t: f64,
                           need: &[bool],
                           out: &mut [SliceLight],
                           mut ranges_out: Option<&mut Vec<super::lit::LitRanges>>|
     -> u64 {
        out.fill(SliceLight::default());
        lit.clear();
        // A textured fillet's material at t, per slice: on the slice's
        // side of the sweep's middle, that face's texture where the
        // slice's centre point projects onto it. The Bevel modifier gives
        // each profile vertex the UV of its projection onto the face of
        // its side but the middle one, which keeps the sharp corner's (a
        // bend over the middle 1/segments of the sweep that the continuous
        // fillet does not have); the Cycles harness projects that one too
        // (`fillets.project_strip_attributes`, measured in the README's
        // comparison notes on coloured_metal).
        slice_materials.clear();
        slice_emission.clear();
        if let Some((m, factors_prepared, factors)) = textured {
            for s in 0..slices {
                let frac = (s as f64 + 0.5) / slices as f64;
                let x = point(phi0 + frac * (phi1 - phi0), t);
                match scene.side_material_at(e, m, usize::from(frac > 0.5), x) {
                    Some(here) => {
                        slice_materials.push(factors_prepared.at(factors, &here));
                        slice_emission.push(here.emission);
                    }
                    None => {
                        slice_materials.push(material.clone());
                        slice_emission.push(emission);
                    }
                }
            }
        }
        for (s, light) in out.iter_mut().enumerate() {
            light.emission = slice_emission.get(s).copied().unwrap_or(emission);
        }
        let here = (!slice_materials.is_empty()).then_some(&*slice_materials);
        let slice_material = |s: usize| here.map_or(material, |h| &h[s]);
        let mut reached = 0u64;
        for (i, light) in scene.lights.iter().enumerate() {
            let ranges = light_reach(light, t, true);
            reached |= reach_bits(i, &ranges);
            if let Some(r) = ranges_out.as_mut() {
                r.push(ranges);
            }
            lit.extend(ranges.ranges().iter().map(|&range| (light, range)));
        }
        if lit.is_empty() {
            return reached;
        }
        // The shading sweep at t: from the faces' shading normals there
        // (they vary along the edge beside a smooth-shaded face), mapped
        // onto the geometric sweep, dφ_geometric = jac dφ_shading.
        let lerp = |a: DVec3, b: DVec3| (a * (1.0 - t) + b * t).try_normalize();
        let su = lerp(e.shading[0][0], e.shading[1][0]).unwrap_or(e.u);
        let nbt = lerp(e.shading[0][1], e.shading[1][1]).unwrap_or_else(|| normal(phi1));
        let sw = (nbt - nbt.dot(su) * su).try_normalize().unwrap_or(e.w);
        let theta_s = super::trig::atan2(nbt.dot(sw), nbt.dot(su));
        // (Flat faces take the geometric bounds as they are, no copy.)
        let (shade_bounds, jac): (&[f64], f64) = if theta_s > 1e-9 {
            mapped.clear();
            mapped.extend(
                cell_bounds
                    .iter()
                    .map(|b| (b - phi0) / (phi1 - phi0) * theta_s),
            );
            (&*mapped, (phi1 - phi0) / theta_s)
        } else {
            (cell_bounds, 1.0)
        };
        // Per needed slice: its centre point, view direction and K.
        for (s, light) in out.iter_mut().enumerate() {
            if need[s] {
                let x = at(centre_normal(s), t);
                let v = cam.view_direction(x);
                light.frame = projection_factor(cam, x, t_dir, v).map(|k| (x, k));
            }
        }
        // Shading angle → the geometric angle of the fillet point.
        let to_geometric = |phi_s: f64| {
            if theta_s > 1e-9 {
                phi0 + phi_s / theta_s * (phi1 - phi0)
            } else {
                phi_s
            }
        };
        let flat = (jac - 1.0).abs() < 1e-12
            && su.abs_diff_eq(e.u, 1e-12)
            && sw.abs_diff_eq(e.w, 1e-12)
            && (shade_bounds[0] - phi0).abs() < 1e-12;
        let closed_form = matches!(
            material.model(),
            crate::shade::principled::Model::Blinn { .. }
        );
        // The lit ranges on the shading sweep (`to_geometric` inverted).
        let to_shading = |psi: f64| {
            if theta_s > 1e-9 {
                (psi - phi0) / (phi1 - phi0) * theta_s
            } else {
                psi
            }
        };
        for &(light, range) in lit.iter() {
            let range = range.map(to_shading);
            // The cos^k lobe's closed form holds the directions fixed: one
            // slice at a time, at the slice's centre. The Principled
            // integrand takes them at every quadrature node.
            let whole = (!closed_form && need.iter().any(|&n| n)).then_some((0, slices));
            // A textured fillet: each slice with its own material.
            let whole = whole.filter(|_| here.is_none());
            let each = (0..slices)
                .filter(|&s| (closed_form || here.is_some()) && need[s])
                .map(|s| (s, s + 1));
            for (g, g_end) in whole.into_iter().chain(each) {
                let material = slice_material(g);
                let (c, c_end) = (g * CELLS, g_end * CELLS);
                let xg = point(
                    to_geometric(0.5 * (shade_bounds[c] + shade_bounds[c_end])),
                    t,
                );
                let vg = cam.view_direction(xg);
                let Some(inc_g) = light.incident(xg) else {
                    continue;
                };
                // The cosines at each quadrature node's own fillet point
                // X = B(t) + sign r G, G the geometric normal (with flat
                // faces the shading sweep is the geometric one).
                let fillet = super::cosines::FilletCosines::new(
                    light.toward(),
                    cam.toward(),
                    base(t),
                    sign * e.radius,
                    (su, sw),
                    (e.u, e.w),
                    flat,
                );
                // ψ = φ0 + φ_s (φ1 − φ0)/θ_s, as `to_geometric`.
                let geometric = (!flat).then(|| {
                    if theta_s > 1e-9 {
                        (phi0, (phi1 - phi0) / theta_s)
                    } else {
                        (0.0, 1.0)
                    }
                });
                super::response::slice_responses_along(
                    su,
                    sw,
                    &shade_bounds[c..=c_end],
                    inc_g.to_light,
                    vg,
                    material,
                    geometric,
                    range,
                    &fillet,
                    cuts,
                    responses,
                );
                for (s, slice_q) in (g..g_end).zip(responses.chunks(CELLS)) {
                    let Some((x, k)) = out[s].frame else {
                        continue;
                    };
                    // The light's irradiance at the slice's own point.
                    let Some(inc_s) = light.incident(x) else {
                        continue;
                    };
                    let irr = inc_s.irradiance;
                    let grey_irr = (irr[0] + irr[1] + irr[2]) / 3.0;
                    let weight = jac * k * grey_irr;
                    for (j, q) in slice_q.iter().enumerate() {
                        for c in 0..3 {
                            out[s].specular[c] += jac * k * irr[c] * q.specular[c];
                            out[s].diffuse[c] += jac * k * irr[c] * q.diffuse[c];
                        }
                        // Where in the slice the specular flux sits: its
                        // grey flux per cell, and its moment in the cell.
                        let cell = s * CELLS + j;
                        let grey_q = q.specular[0] + q.specular[1] + q.specular[2];
                        let (lo, hi) = (shade_bounds[cell], shade_bounds[cell + 1]);
                        out[s].cells[j] += weight * grey_q;
                        out[s].cell_moments[j] += weight * (q.moment - lo * grey_q) / (hi - lo);
                    }
                }
            }
        }
        reached
    };

    // Pass 1: per splat step, the screen frame and which cells are seen
    // (at each cell's centre): `seen[first..first + slices × CELLS]`, slice
    // s's cells from first + s × CELLS.
    step_list.clear();
    seen.clear();
    for j in 0..steps {
        let t = ta + dt * (j as f64 + 0.5);
        let mid = point(phi0 + half, t);
        let view = cam.view_direction(mid);
        if t_dir.cross(view).length() < 1e-9 {
            continue; // the edge points at the viewer: no length on screen
        }
        let c_mid = cam.to_camera(mid);
        let jt = cam.project_vector(c_mid, t_dir);
        let jt_len = (jt[0] * jt[0] + jt[1] * jt[1]).sqrt();
        if jt_len <= 0.0 {
            continue;
        }
        let first = seen.len();
        seen.extend((0..slices * CELLS).map(|c| {
            cam.project(at(cell_normal(c), t))
                .is_some_and(|(sx, sy, depth)| visible(sx, sy, depth, t))
        }));
        step_list.push(Step {
            t,
            at_end: [j == 0, j + 1 == steps],
            view,
            c_mid,
            n_s: [-jt[1] / jt_len, jt[0] / jt_len],
            first,
        });
    }
    // Pass 2: the light at nodes about every LIGHT_PX along the edge,
    // computed only for slices some nearby step sees; the steps
    // interpolate it linearly. An edge of one step (most edges of a large
    // assembly) takes one node, at its middle, and needs no turn measured.
    // Any longer edge has a node at each end (the first and last steps'
    // own points) and the rest evenly between, so that every step lies
    // between two nodes: steps beyond the outer nodes took the nearer
    // node's light unchanged, up to half a node spacing from each end.
    // With the outer nodes on the end steps, the brute-force check of
    // mitred rims (`mitred_rims_match_a_brute_force_surface_integral`)
    // went from RMSE 0.39, 0.54, 0.38, 0.39% to 0.26, 0.33, 0.13, 0.19%,
    // and the boss-and-pocket cove
    // (`shadow_boundaries_on_a_fillet_match_a_brute_force_integral`)
    // from 5.7% to 1.9% (0.36% with the nodes added where its shadow
    // boundary moves, below).
    // Gaps between nodes: enough that across each every light's half
    // vector, relative to the shading sweep, turns by at most LOBE_STEP
    // of the lobe's width (the light changes with the lobe's position on
    // the fillet, not with screen distance), and at most one fewer than
    // the steps: then the nodes fall on the steps' own points, each step's
    // light exact.
    let lobe_width = material.lobe_width(0.02);
    let nodes = if steps <= 1 {
        1
    } else {
        let half_vector = |light: &crate::render::scene::Light, t: f64| {
            let x = point(phi0 + half, t);
            light
                .incident(x)
                .and_then(|inc| (inc.to_light + cam.view_direction(x)).try_normalize())
        };
        let turn = scene
            .lights
            .iter()
            .filter_map(|l| {
                let (a, b) = (half_vector(l, ta)?, half_vector(l, tb)?);
                Some(a.dot(b).clamp(-1.0, 1.0).acos())
            })
            .fold(0.0f64, f64::max);
        // Beside a smooth-shaded face the shading sweep itself turns along the
        // edge, and the highlight moves across the fillet with it: that turn
        // adds to the half vector's.
        let sweep_turn = (0..2)
            .map(|side| {
                let (a, b) = (e.shading[0][side], e.shading[1][side]);
                a.dot(b).clamp(-1.0, 1.0).acos()
            })
            .fold(0.0f64, f64::max);
        let turn = turn + sweep_turn;
        let gaps = ((turn / (LOBE_STEP * lobe_width)).ceil() as usize)
            .max((screen_len / LIGHT_PX).ceil() as usize)
            .max(texture_gaps)
            .clamp(1, steps - 1);
        gaps + 1
    };
    let (first_t, last_t) = (ta + 0.5 * dt, tb - 0.5 * dt);
    let uniform_t = |k: usize| {
        if nodes == 1 {
            0.5 * (ta + tb)
        } else {
            first_t + (last_t - first_t) * k as f64 / (nodes - 1) as f64
        }
    };
    let uniform_bracket = |t: f64| -> (usize, usize) {
        if nodes == 1 {
            return (0, 0);
        }
        let x = ((t - first_t) / (last_t - first_t) * (nodes - 1) as f64)
            .clamp(0.0, (nodes - 1) as f64);
        let k0 = (x.floor() as usize).min(nodes - 2);
        (k0, k0 + 1)
    };
    // Node k needs `need[k * slices..(k + 1) * slices]`.
    need.clear();
    need.resize(nodes * slices, false);
    let seen = &*seen;
    let slice_seen = |st: &Step, s: usize| {
        seen[st.first + s * CELLS..st.first + (s + 1) * CELLS]
            .iter()
            .any(|&c| c)
    };
    for st in step_list.iter() {
        let (k0, k1) = uniform_bracket(st.t);
        for s in 0..slices {
            if slice_seen(st, s) {
                need[k0 * slices + s] = true;
                need[k1 * slices + s] = true;
            }
        }
    }
    node_light.clear();
    node_light.resize(nodes * slices, SliceLight::default());
    node_lit.clear();
    node_ts.clear();
    node_reached.clear();
    node_ranges.clear();
    let light_count = scene.lights.len();
    for (k, (need, light)) in need
        .chunks(slices)
        .zip(node_light.chunks_mut(slices))
        .enumerate()
    {
        let needed = need.iter().any(|&n| n);
        node_reached.push(if needed {
            lighting_at(uniform_t(k), need, light, Some(&mut *node_ranges))
        } else {
            node_ranges.resize(node_ranges.len() + light_count, Default::default());
            0
        });
        node_lit.push(needed);
        node_ts.push(uniform_t(k));
    }
    // Where two neighbouring nodes differ in the lights that reach the
    // fillet, a shadow boundary crosses it between them, and linear
    // interpolation would spread its step over their distance (up to
    // LIGHT_PX). The boundary is found by bisection (shadow rays only) to
    // within one splat step, and a node is added on either side of it.
    // Where the same lights reach both, a shadow boundary may still move
    // across the fillet between them (the pocket's rim shadow over its
    // floor cove): the lit part moves by `LitRanges::moved_from`, and
    // nodes are added evenly between them, at most one per step, so that
    // it moves by at most LOBE_STEP of the lobe's width from node to
    // node, as the half vector does.
    // The spans to search: between neighbouring nodes, and the nodes
    // whose slices the span's steps need.
    for k in 1..nodes {
        let (k0, k1) = (k - 1, k);
        if !(node_lit[k0] && node_lit[k1]) {
            continue;
        }
        let node = |k: usize| (uniform_t(k), node_reached[k]);
        let (from, to) = (node(k0), node(k1));
        // Their steps lie between nodes k0 and k1: they need what those
        // two need.
        span_need.clear();
        span_need.extend((0..slices).map(|s| need[k0 * slices + s] || need[k1 * slices + s]));
        if from.1 == to.1 {
            let moved = (0..light_count)
                .map(|i| {
                    let (a, b) = (k0 * light_count + i, k1 * light_count + i);
                    node_ranges[a].moved_from(&node_ranges[b])
                })
                .fold(0.0f64, f64::max);
            let span_steps = ((to.0 - from.0) / dt).round() as usize;
            let gaps = ((moved / (LOBE_STEP * lobe_width)).ceil() as usize).min(span_steps);
            for j in 1..gaps {
                let t = from.0 + (to.0 - from.0) * j as f64 / gaps as f64;
                let first = node_light.len();
                node_light.resize(first + slices, SliceLight::default());
                lighting_at(t, span_need, &mut node_light[first..], None);
                node_lit.push(true);
                node_ts.push(t);
            }
            continue;
        }
        let mut from = from;
        // Each boundary in turn, from the span's start on: bisect
        // [from, to] for where the reach first changes, add the nodes
        // about it, and go on from there (a light may cross its peak and
        // leave the section within one span), at most MAX_BOUNDARIES
        // times.
        for _ in 0..MAX_BOUNDARIES {
            if from.1 == to.1 || to.0 - from.0 <= dt {
                break;
            }
            let (mut lo, mut hi) = (from.0, to);
            while hi.0 - lo > dt {
                let mid = 0.5 * (lo + hi.0);
                let at_mid = reached_by(mid);
                if at_mid == from.1 {
                    lo = mid;
                } else {
                    hi = (mid, at_mid);
                }
            }
            for t in [lo, hi.0] {
                let first = node_light.len();
                node_light.resize(first + slices, SliceLight::default());
                lighting_at(t, span_need, &mut node_light[first..], None);
                node_lit.push(true);
                node_ts.push(t);
            }
            from = hi;
        }
    }
    // The nodes in order along the edge.
    node_order.clear();
    node_order.extend(0..node_ts.len() as u32);
    node_order.sort_by(|&a, &b| node_ts[a as usize].total_cmp(&node_ts[b as usize]));
    let sorted_t = |i: usize| node_ts[node_order[i] as usize];
    let count = node_order.len();
    // The nodes about t (their storage indices) and t's fraction of the
    // way from one to the other; past the first or last node, that node.
    let bracket = |t: f64| -> (usize, usize, f64) {
        let above = node_order.partition_point(|&k| node_ts[k as usize] <= t);
        let (i0, i1) = match above {
            0 => (0, 0),
            n if n >= count => (count - 1, count - 1),
            n => (n - 1, n),
        };
        let (t0, t1) = (sorted_t(i0), sorted_t(i1));
        let f = if t1 > t0 {
            ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (node_order[i0] as usize, node_order[i1] as usize, f)
    };
    let node_t = |k: usize| node_ts[k];
    let node_light = |k: usize| node_lit[k].then(|| &node_light[k * slices..(k + 1) * slices]);

    // Pass 3: splat every step. Each step projects the cell bounds it
    // needs once (`bound_ends`, cleared per step).
    bound_ends.clear();
    bound_ends.resize(slices * CELLS + 1, None);
    let frame = (cam.width, cam.height);
    for st in step_list.iter() {
        let (t, view, c_mid, n_s) = (st.t, st.view, st.c_mid, st.n_s);
        out.begin_step();
        bound_ends.fill(None);
        let (k0, k1, f) = bracket(t);
        let lights = match (node_light(k0), node_light(k1)) {
            (Some(l0), Some(l1)) => Some((l0, l1)),
            _ => None,
        };
        for (s, (l0, l1)) in (0..slices)
            .filter(|&s| slice_seen(st, s))
            .filter_map(|s| lights.map(|l| (s, l)))
        {
            let mix = |a: f64, b: f64| a * (1.0 - f) + b * f;
            let mix3 = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|c| mix(a[c], b[c]) * e.radius);
            let (l0, l1) = (&l0[s], &l1[s]);
            // A slice partly hidden keeps its seen cells' light: their
            // share of its grey specular flux, and of its diffuse flux and
            // coverage evenly.
            let cell_seen: [bool; CELLS] = std::array::from_fn(|c| seen[st.first + s * CELLS + c]);
            let cells_all: [f64; CELLS] = std::array::from_fn(|c| mix(l0.cells[c], l1.cells[c]));
            let keep = |c: usize, v: f64| if cell_seen[c] { v } else { 0.0 };
            let cells: [f64; CELLS] = std::array::from_fn(|c| keep(c, cells_all[c]));
            let moments: [f64; CELLS] =
                std::array::from_fn(|c| keep(c, mix(l0.cell_moments[c], l1.cell_moments[c])));
            let seen_count = cell_seen.iter().filter(|&&c| c).count() as f64;
            let seen_share = seen_count / CELLS as f64;
            let (grey_all, grey) = (cells_all.iter().sum::<f64>(), cells.iter().sum::<f64>());
            let spec_share = if grey_all > 0.0 {
                grey / grey_all
            } else {
                seen_share
            };
            let spec = mix3(l0.specular, l1.specular).map(|v| v * spec_share);
            let diff = mix3(l0.diffuse, l1.diffuse).map(|v| v * seen_share);
            // The fillet's own coverage: its projected width at this step
            // (at a node's own parameter, with the node's K).
            let cached = (f == 0.0 && node_t(k0) == t).then_some(l0.frame).flatten();
            let (xs, k) = match cached {
                Some((x, k)) => (x, Some(k)),
                None => {
                    let x = at(centre_normal(s), t);
                    (x, projection_factor(cam, x, t_dir, cam.view_direction(x)))
                }
            };
            let vs = cam.view_direction(xs);
            let width = k.map_or(0.0, |k| e.radius * k * facing_width(s, vs)) * seen_share;
            if width <= 0.0 && spec.iter().chain(&diff).all(|&v| v <= 0.0) {
                continue;
            }
            // The slice's bound lines on screen; the band between them holds
            // it, the specular flux spread across it by where it sits in the
            // slice, the diffuse flux and the coverage evenly, each split
            // over pixels by exact area. Within one pixel that is all; a
            // band that crosses a pixel line is drawn as its cells' bands,
            // so that where the flux sits on screen departs from the fillet
            // only by within a cell: the arc between two bounds Δφ apart
            // departs from their chord by r(1 − cos(Δφ/2)), and the fillet
            // point at a fraction of the way from one to the other from that
            // fraction of the chord by as much.
            let mut bound_line = |i: usize| {
                *bound_ends[i].get_or_insert_with(|| {
                    let n = bound_frame(i).0;
                    let (t0, t1) = span(st, centre_offset + sign * e.radius * n);
                    cam.project(at(n, t0))
                        .zip(cam.project(at(n, t1)))
                        .map(|(a, b)| ([a.0, a.1], [b.0, b.1]))
                })
            };
            let (Some(lo), Some(hi)) = (bound_line(s * CELLS), bound_line((s + 1) * CELLS)) else {
                continue;
            };
            // The slice's own emission, over the area it covers.
            let glow: [f64; 3] = std::array::from_fn(|c| mix(l0.emission[c], l1.emission[c]));
            let mut add = |pixel: u32, spec_len: f64, even_len: f64| {
                let area = width * even_len;
                out.add(
                    pixel,
                    std::array::from_fn(|c| spec[c] * spec_len + glow[c] * area),
                    diff.map(|v| v * even_len),
                    area,
                    0.0,
                )
            };
            if within_one_pixel(&lo, &hi) {
                // The seen cells evenly, for the diffuse flux and coverage.
                let seen_cells = Density::cells(
                    &cell_seen.map(|c| f64::from(u8::from(c))),
                    &cell_seen.map(|c| 0.5 * f64::from(u8::from(c))),
                );
                let densities = [Density::cells(&cells, &moments), seen_cells];
                splat_band(lo, hi, &densities, frame, band, |pixel, [w, even]| {
                    add(pixel, w, even)
                });
                continue;
            }
            for c in (0..CELLS).filter(|&c| cell_seen[c]) {
                let (Some(a), Some(b)) = (bound_line(s * CELLS + c), bound_line(s * CELLS + c + 1))
                else {
                    continue;
                };
                let spec_share = if grey > 0.0 { cells[c] / grey } else { 0.0 };
                let densities = [Density::cells(&[cells[c]], &[moments[c]]), Density::even()];
                splat_band(a, b, &densities, frame, band, |pixel, [w, even]| {
                    add(pixel, spec_share * w, even / seen_count)
                });
            }
        }
        // The face strips the fillet replaces, seen from their front.
        let strip = e.radius * half.tan();
        for (face_normal, into) in crate::render::strips::face_strips(e) {
            if face_normal.dot(view) <= 0.0 {
                continue;
            }
            let jd = cam.project_vector(c_mid, into);
            let width_px = (n_s[0] * jd[0] + n_s[1] * jd[1]).abs() * strip;
            let parts = ((width_px / SLICE_PX).ceil() as usize).clamp(1, 256);
            // Part k is the band between `along` = strip k / parts and
            // strip (k + 1) / parts, judged visible at its centre. A run
            // of seen parts is drawn as one band, its coverage even over
            // the run's own region on screen (the projected strip is a
            // quadrilateral, which the band between its bound lines
            // sweeps). Drawn part by part, each part took an equal share,
            // though in perspective the parts' widths on screen differ
            // (by about 1% across the hex prism's grazing faces, whose
            // composite's RMSE against Cycles drops from 0.154 to 0.137).
            let line = |k: usize| {
                let along = strip * k as f64 / parts as f64;
                let at = |tt: f64| e.p0 + axis * tt + into * along;
                let (t0, t1) = span(st, into * along);
                cam.project(at(t0))
                    .zip(cam.project(at(t1)))
                    .map(|(a, b)| ([a.0, a.1], [b.0, b.1]))
            };
            let cut = width_px / parts as f64;
            let seen = |k: usize| {
                let centre = e.p0 + axis * t + into * (strip * (k as f64 + 0.5) / parts as f64);
                cam.project(centre)
                    .is_some_and(|(sx, sy, depth)| visible(sx, sy, depth, t))
            };
            // Each run of seen parts [first, k): drawn when it ends.
            let mut run_from = None;
            for k in 0..=parts {
                let part_seen = k < parts && seen(k);
                match (run_from, part_seen) {
                    (None, true) => run_from = Some(k),
                    (Some(first), false) => {
                        run_from = None;
                        if let (Some(a), Some(b)) = (line(first), line(k)) {
                            let run_cut = cut * (k - first) as f64;
                            let even = [Density::even(); 2];
                            splat_band(a, b, &even, frame, band, |pixel, [even, _]| {
                                out.add(pixel, [0.0; 3], [0.0; 3], 0.0, run_cut * even)
                            });
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    out.splats
}

/// How far the edge pass cuts each fillet back at its ends, and the corner
/// patches: [`trims`], except where a patch joins a fillet, which then ends
/// where the patch begins.
pub fn trims_and_corners(edges: &[WorldEdge], extent: f64) -> EdgeEnds {
    let ends = ends_by_vertex(edges, extent);
    let mut trims = trims_at(edges, &ends);
    let corners = super::corner::find_corners(edges, &ends);
    for c in &corners {
        for &(i, end, foot) in &c.trims {
            trims[i][end] = foot;
        }
    }
    let mitres = mitres_at(edges, &ends, &trims);
    EdgeEnds {
        trims,
        mitres,
        corners,
    }
}

/// How the fillets end at their vertices.
pub struct EdgeEnds {
    /// Per edge, how far its fillet is cut back at P0 and P1 (world units).
    pub trims: Vec<[f64; 2]>,
    /// Per edge, the mitre plane's normal at P0 and P1 where the next
    /// fillet continues it ([`mitres_at`]).
    pub mitres: Vec<[Option<Mitre>; 2]>,
    /// The corner patches.
    pub corners: Vec<super::corner::Corner>,
}

/// Render the edge layer.
pub fn render_edges(
    scene: &Scene,
    bvh: &Bvh,
    faces: &FaceBuffers,
    prepared: &[Prepared],
    progress: &indicatif::ProgressBar,
) -> EdgeBuffers {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let EdgeEnds {
        trims,
        mitres,
        corners,
    } = trims_and_corners(&scene.edges, scene.extent);
    // One step per edge and per corner patch: where most vertices get a
    // patch, the patches can take most of the pass (75% of its
    // instructions on the 34k assembly with a 0.005 radius).
    progress.set_length((scene.edges.len() + corners.len()) as u64);
    let occluders = CutAway::new(scene, bvh);
    let per_edge: Vec<Vec<Splat>> = scene
        .edges
        .par_iter()
        .zip(trims.par_iter().zip(mitres.par_iter()))
        .map_init(DrawScratch::default, |scratch, (e, (&trim, &mitre))| {
            let s = draw_edge(
                scene,
                &occluders,
                faces,
                prepared,
                e,
                (trim, mitre),
                scratch,
            );
            progress.inc(1);
            s
        })
        .collect();
    if !corners.is_empty() {
        progress.set_prefix("corners");
    }
    let per_corner: Vec<Vec<Splat>> = corners
        .par_iter()
        .map(|c| {
            let (material, emission) = super::corner::corner_material(scene, prepared, c);
            let mut s = super::corner::draw_corner(scene, &occluders, faces, &material, c);
            glow(&mut s, emission);
            progress.inc(1);
            s
        })
        .collect();
    // Accumulate in edge order, then the corners in vertex order: the same
    // sums whatever the thread count. Splats touch few pixels (a 1M-triangle
    // frame: about one per edge drawn), so they are grouped by pixel with a
    // counting sort (stable: each pixel's splats keep edge order) and each
    // pixel's run summed in f64 in that order, rather than kept in
    // full-frame f64 buffers that would mostly add zeros.
    let mut drawn = 0;
    let mut starts = vec![0u32; w * h + 1];
    for splats in per_edge.iter().chain(&per_corner) {
        for s in splats {
            starts[s.pixel as usize + 1] += 1;
        }
    }
    for p in 0..w * h {
        starts[p + 1] += starts[p];
    }
    // Corner splats claim no edge id: tagged past the last edge.
    let corner_tag = u32::MAX;
    let mut next = starts;
    let unset = Splat::default();
    let mut tagged: Vec<(u32, &Splat)> = vec![(corner_tag, &unset); next[w * h] as usize];
    let tags = (0..per_edge.len() as u32).chain(std::iter::repeat(corner_tag));
    for (k, splats) in tags.zip(per_edge.iter().chain(&per_corner)) {
        drawn += usize::from(k != corner_tag && !splats.is_empty());
        for s in splats {
            let at = &mut next[s.pixel as usize];
            tagged[*at as usize] = (k, s);
            *at += 1;
        }
    }
    let mut out = EdgeBuffers {
        corners: per_corner.iter().filter(|s| !s.is_empty()).count(),
        radiance: vec![[0.0; 3]; w * h],
        diffuse: vec![[0.0; 3]; w * h],
        coverage: vec![0.0; w * h],
        cut: vec![0.0; w * h],
        edge_id: vec![0; w * h],
        drawn,
    };
    for run in tagged.chunk_by(|a, b| a.1.pixel == b.1.pixel) {
        let p = run[0].1.pixel as usize;
        let (mut rgb, mut diff, mut area, mut cut) = ([0.0f64; 3], [0.0f64; 3], 0.0f64, 0.0f64);
        for (_, s) in run {
            for c in 0..3 {
                rgb[c] += s.rgb[c] as f64;
                diff[c] += s.diffuse[c] as f64;
            }
            area += s.area as f64;
            cut += s.cut as f64;
        }
        // The edge covering most of the pixel: each edge's splats here
        // summed, the first edge kept on a tie.
        let mut best = (0.0f32, 0u32);
        for edge_run in run.chunk_by(|a, b| a.0 == b.0) {
            if edge_run[0].0 == corner_tag {
                continue;
            }
            let a: f32 = edge_run.iter().map(|(_, s)| s.area).sum();
            if a > best.0 {
                best = (a, scene.edges[edge_run[0].0 as usize].id);
            }
        }
        out.radiance[p] = rgb.map(|v| v as f32);
        out.diffuse[p] = diff.map(|v| v as f32);
        out.coverage[p] = area.min(1.0) as f32;
        out.cut[p] = cut.min(1.0) as f32;
        out.edge_id[p] = best.1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Remembering the last triangle judged against an edge's own faces
    /// changes the work, not the answer: at points near every edge of the
    /// comparison scenes (screen positions within a pixel of its
    /// projection, depths 2% either side of it), one memory per edge, as
    /// the edge pass keeps it, answers as a fresh memory at every point does. Some of
    /// the points must be hidden and some not, so both answers are tried.
    #[test]
    fn remembered_coplanarity_never_changes_visibility() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut rng = crate::test_rng::XorShift::new(0x5DEE_CE66_D1CE_4E5B);
        let (mut total, mut hidden, mut remembered) = (0usize, 0usize, 0usize);
        for name in [
            "cube_four_lights",
            "box_subpixel",
            "l_bracket_sun",
            "hex_prism",
            "spot_dielectric",
        ] {
            let path = root.join(format!("fixtures/comparison/{name}.glb"));
            let (scene, bvh, prepared) =
                crate::render::face::tests::scene_of(&path, 160, 120, true);
            let faces = crate::render::face::tests::default_faces(&scene, &bvh, &prepared);
            for e in &scene.edges {
                let (own, last) = (own_faces(e), Cell::new(NOT_SEEN));
                for _ in 0..64 {
                    let p = e.p0 + (e.p1 - e.p0) * rng.unit();
                    let Some((sx, sy, depth)) = scene.camera.project(p) else {
                        continue;
                    };
                    let at = (
                        sx + 2.0 * rng.unit() - 1.0,
                        sy + 2.0 * rng.unit() - 1.0,
                        depth * (0.98 + 0.04 * rng.unit()),
                    );
                    let fresh = Cell::new(NOT_SEEN);
                    let plain =
                        hidden_behind(&scene, &faces, &own, &[], e.p0, at, &fresh).is_none();
                    let before = last.get();
                    let kept = hidden_behind(&scene, &faces, &own, &[], e.p0, at, &last).is_none();
                    assert_eq!(plain, kept, "{name}: edge {} at {at:?}", e.id);
                    total += 1;
                    hidden += usize::from(!plain);
                    remembered += usize::from(before != NOT_SEEN && before == last.get());
                }
            }
        }
        eprintln!("{total} points, {hidden} hidden, {remembered} with the memory unchanged");
        assert!(hidden > 0 && hidden < total, "{hidden} of {total} hidden");
    }

    #[test]
    fn pixel_clipping_conserves_length() {
        let mut out = Vec::new();
        clip_to_pixels([0.3, 0.2], [5.7, 3.9], 10, 10, &mut out);
        let total: f64 = out.iter().map(|p| p.1).sum();
        let expect = (5.4f64 * 5.4 + 3.7 * 3.7).sqrt();
        assert!((total - expect).abs() < 1e-12);
        // Every piece lies in a pixel the segment crosses.
        assert!(out.iter().all(|&(p, _)| p < 100));
        assert_eq!(out.first().unwrap().0, 0);
        assert_eq!(out.last().unwrap().0, 3 * 10 + 5);
    }

    /// The merged crossings give exactly the pieces of the plain method:
    /// every parameter where the segment meets a pixel line, sorted, and
    /// each gap between two of them given to the pixel of its midpoint.
    /// Over segments in every direction, axis-aligned ones, ones through
    /// pixel corners, ones ending on pixel lines and ones leaving the
    /// frame.
    #[test]
    fn pixel_clipping_matches_sorted_crossings() {
        fn sorted_crossings(a: [f64; 2], b: [f64; 2], w: usize, h: usize) -> Vec<(u32, f64)> {
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if len <= 0.0 {
                return Vec::new();
            }
            let mut ts = vec![0.0, 1.0];
            for axis in 0..2 {
                if d[axis] != 0.0 {
                    let (lo, hi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
                    let mut k = lo.floor() + 1.0;
                    while k < hi {
                        ts.push((k - a[axis]) / d[axis]);
                        k += 1.0;
                    }
                }
            }
            ts.sort_by(f64::total_cmp);
            let mut out = Vec::new();
            for pair in ts.windows(2) {
                let (t0, t1) = (pair[0], pair[1]);
                let tm = 0.5 * (t0 + t1);
                let (x, y) = (a[0] + d[0] * tm, a[1] + d[1] * tm);
                if t1 > t0 && x >= 0.0 && y >= 0.0 && x < w as f64 && y < h as f64 {
                    out.push(((y as usize * w + x as usize) as u32, (t1 - t0) * len));
                }
            }
            out
        }
        let mut cases = vec![
            ([1.0, 1.0], [4.0, 4.0]),
            ([4.0, 1.0], [1.0, 4.0]),
            ([2.5, 1.0], [2.5, 6.0]),
            ([6.0, 2.5], [1.0, 2.5]),
            ([2.0, 2.0], [2.0, 2.0]),
            ([-1.5, 3.2], [12.0, 4.1]),
            ([0.25, 0.75], [0.5, 0.5]),
            ([-20000.5, 3.3], [5.5, 4.1]),
            ([4.2, 30000.0], [6.7, -2.5]),
        ];
        // A fixed pseudo-random spread of short and long segments.
        let mut rng = crate::test_rng::XorShift::new(0x2545_F491_4F6C_DD1D);
        let mut next = || rng.unit();
        for _ in 0..2000 {
            let a = [12.0 * next() - 1.0, 12.0 * next() - 1.0];
            let reach = if next() < 0.5 { 0.6 } else { 8.0 };
            let b = [
                a[0] + reach * (2.0 * next() - 1.0),
                a[1] + reach * (2.0 * next() - 1.0),
            ];
            cases.push((a, b));
        }
        for (a, b) in cases {
            let mut out = Vec::new();
            clip_to_pixels(a, b, 10, 10, &mut out);
            assert_eq!(out, sorted_crossings(a, b, 10, 10), "segment {a:?} → {b:?}");
        }
    }
}
