//! The face pass: rasterise every triangle into a depth buffer of jittered
//! stratified samples, shade every sample, and box-filter them into pixels.
//!
//! - Coverage: n × n samples per pixel, one per stratum of the pixel
//!   square, each jittered by a fixed hash of (pixel, sample), so the mean
//!   over them estimates the box filter of width 1 (Cycles' BOX filter).
//! - Smooth pixels: where one triangle holds every base sample of a pixel
//!   and the 2 × 2 of them nearest the two-point Gauss rule, with those of
//!   the eight neighbouring pixels, agree on every light and spread by at
//!   most 5% in shading, those four alone are shaded and averaged (mostly
//!   the insides of faces; the mean moves by at most about 0.6%, see
//!   `SMOOTH_SPREAD`).
//! - Pixels crossed by a shadow boundary of any light (samples in front of
//!   it disagree on whether they see it) are rasterised and shaded again
//!   at m × m samples. In each 2 × 2 block of them the first sample
//!   traces every shadow ray; the other three trace only the lights on
//!   which the first samples of that block and its neighbours disagree.
//! - Pixels crossed by a geometry edge (their samples disagree on the
//!   triangle, or a front-facing triangle overlaps the pixel without
//!   winning a sample) get each visible triangle's area in closed form (m ×
//!   m coverage samples where too many meet), each taking its triangle's
//!   mean shading over the base samples: coverage, which carries the
//!   contrast at an edge, is resolved finely, shading at the base rate.
//!   Not so where one continuous surface covers the whole pixel with
//!   nothing showing in front (the triangulation of a face crossing it,
//!   `continuous_surface`): its base samples serve as one triangle's.
//! - Depth is compared as an affine function of screen position (1/z in
//!   perspective, z in orthographic), ties broken by the lower triangle id.
//! - Shading: the exact hit of the sample's ray with the winning triangle,
//!   the file's normals interpolated (flat faces without them), both sides
//!   shaded (normals turned towards the viewer as Cycles does), and one
//!   shadow ray per light against the [`Bvh`].
//!
//! - Culling: the back faces of closed solids wholly beyond the near
//!   plane are left out of the raster ([`super::solids`]); they would win
//!   no sample and show in no pixel's exact coverage, but they doubled the
//!   triangles a pixel had to sort out.
//!
//! Every pixel is computed from its own samples only, so the result does
//! not depend on how tiles are spread over threads.

use glam::DVec3;
use rayon::prelude::*;

use super::bvh::{Bvh, Occluder};
use super::scene::{Projection, Scene};
use crate::shade::principled::Prepared;

use super::coverage::{self, CoverTri, HalfPlane};
use super::strips::FaceStrips;

/// Pixels per side of a raster tile.
const TILE: usize = 16;

/// Sampling rates: `base` × `base` samples per pixel everywhere, `refine` ×
/// `refine` where the base samples disagree; with `smooth`, a pixel whose
/// shading is smooth over it and its neighbours is shaded at 2 × 2 of its
/// base samples only (`smooth_subset`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    pub base: usize,
    pub refine: usize,
    pub smooth: bool,
}

impl Default for Sampling {
    /// 4 × 4 everywhere, 16 × 16 on edges and shadow boundaries, smooth
    /// pixels at 2 × 2.
    fn default() -> Self {
        Sampling {
            base: 4,
            refine: 16,
            smooth: true,
        }
    }
}

/// The face pass's outputs, and the buffers the edge pass needs.
pub struct FaceBuffers {
    pub width: usize,
    pub height: usize,
    /// Base samples per pixel side.
    pub base: usize,
    pub radiance: Vec<[f32; 3]>,
    /// Fraction of the pixel covered by geometry.
    pub coverage: Vec<f32>,
    /// Nearest camera depth over the pixel's samples (∞ for none).
    pub depth: Vec<f32>,
    /// Mean shading normal (world space) over covered samples.
    pub normal: Vec<[f32; 3]>,
    /// 1 + the triangle covering most of the pixel's samples; 0 for none.
    pub face_id: Vec<u32>,
    /// Mean radiance of the pixel's samples that land in the face strips
    /// the fillets replace (`strips`), each shaded at its own position;
    /// None where no sample did. The composite takes the strips' light
    /// away at this radiance.
    pub strip_radiance: Vec<Option<[f32; 3]>>,
    /// Per pixel, which of the pixels holding their base samples it is
    /// (its samples start at that number × base² in `sample_tri` and
    /// `sample_depth`), or `u32::MAX` for a pixel where no sample sees
    /// anything (often most of a frame: only the pixels with geometry
    /// hold their samples).
    pub samples_at: Vec<u32>,
    /// Per base sample of the pixels that hold them (pixel-major): the
    /// visible triangle or `u32::MAX`.
    pub sample_tri: Vec<u32>,
    /// Per base sample held: camera depth of the visible surface (∞ for
    /// none).
    pub sample_depth: Vec<f32>,
    /// Pixels that were refined.
    pub refined_pixels: usize,
    /// Pixels shaded at their smooth subset alone (`smooth_subset`).
    pub smooth_pixels: usize,
}

impl FaceBuffers {
    /// The base sample of pixel (px, py) nearest to image position (x, y):
    /// the triangle it sees (`u32::MAX` for none) and that surface's camera
    /// depth (∞ for none).
    pub fn nearest_sample(&self, px: usize, py: usize, x: f64, y: f64) -> (u32, f32) {
        let first = self.samples_at[py * self.width + px];
        if first == u32::MAX {
            return (u32::MAX, f32::INFINITY);
        }
        let n = self.base;
        let fx = ((x - px as f64) * n as f64)
            .floor()
            .clamp(0.0, (n - 1) as f64) as usize;
        let fy = ((y - py as f64) * n as f64)
            .floor()
            .clamp(0.0, (n - 1) as f64) as usize;
        let k = first as usize * n * n + fy * n + fx;
        (self.sample_tri[k], self.sample_depth[k])
    }
}

/// A deterministic hash of a sample to [0, 1)² (PCG-style mixing).
fn jitter(px: usize, py: usize, k: usize, salt: u32) -> (f64, f64) {
    let mut h = (px as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (py as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (k as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ salt as u64;
    let mut next = || {
        h ^= h >> 33;
        h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        h ^= h >> 33;
        h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
        h ^= h >> 33;
        (h >> 11) as f64 / (1u64 << 53) as f64
    };
    (next(), next())
}

/// Position of sample k of an n × n stratified set in pixel (px, py).
pub fn sample_position(px: usize, py: usize, k: usize, n: usize) -> (f64, f64) {
    let (i, j) = (k % n, k / n);
    let (u, v) = jitter(px, py, k, n as u32);
    (
        px as f64 + (i as f64 + u) / n as f64,
        py as f64 + (j as f64 + v) / n as f64,
    )
}

/// A triangle (or a piece of one clipped at the near plane) on screen.
#[derive(Clone, Copy, Debug)]
struct ScreenTri {
    xy: [[f64; 2]; 3],
    /// Depth key at the corners: affine on screen, larger is nearer.
    key: [f64; 3],
    inv_area: f64,
    id: u32,
    /// Its wound normal faces the camera.
    front: bool,
    /// It may show: it faces the camera by its solid's outward normal, or
    /// it bounds no closed solid (a sheet is seen from either side). A
    /// miss of such a triangle is worth refining; the back faces of a
    /// closed solid are hidden by its front, whichever way it is wound.
    may_show: bool,
    bbox: [i64; 4],
}

impl ScreenTri {
    /// Whether the triangle overlaps the unit pixel square at (px, py):
    /// the bounding boxes overlap and, for each edge, the square's corner
    /// furthest inside is inside (the separating-axis test of a triangle
    /// and a box).
    fn overlaps_pixel(&self, px: f64, py: f64) -> bool {
        let [a, b, c] = self.xy;
        for (p, q) in [(b, c), (c, a), (a, b)] {
            // e(x, y) = (q − p) × ((x, y) − p) is largest at this corner.
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let x = if dy < 0.0 { px + 1.0 } else { px };
            let y = if dx > 0.0 { py + 1.0 } else { py };
            if dx * (y - p[1]) - dy * (x - p[0]) < 0.0 {
                return false;
            }
        }
        true
    }

    /// The triangle's edges and depth key in the coordinates of pixel
    /// (px, py), for exact coverage. The key is the barycentric blend of
    /// the corners' keys, Σ w_i(x, y) k_i / area with w_i the edge
    /// functions, which is affine.
    fn cover(&self, px: f64, py: f64) -> CoverTri {
        let [a, b, c] = self.xy.map(|p| [p[0] - px, p[1] - py]);
        let edge = HalfPlane::left_of;
        let edges = [edge(b, c), edge(c, a), edge(a, b)];
        let blend = |f: fn(&HalfPlane) -> f64| {
            (0..3).map(|i| f(&edges[i]) * self.key[i]).sum::<f64>() * self.inv_area
        };
        CoverTri {
            edges,
            key: HalfPlane {
                a: blend(|h| h.a),
                b: blend(|h| h.b),
                c: blend(|h| h.c),
            },
            id: self.id,
        }
    }

    /// The first and last sample cells (i, j) of pixel (px, py)'s n × n
    /// grid that the triangle's screen box reaches, with one spare cell
    /// each side: sample (i, j) lies in cell (i, j) (see
    /// [`sample_position`]), so the samples of other cells are outside the
    /// triangle.
    fn sample_cells(&self, px: usize, py: usize, n: usize) -> ([usize; 2], [usize; 2]) {
        let [a, b, c] = self.xy;
        let last = (n - 1) as f64;
        let cell = |v: f64, origin: usize, spare: f64| {
            (((v - origin as f64) * n as f64).floor() + spare).clamp(0.0, last) as usize
        };
        let (lo_x, hi_x) = (a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]));
        let (lo_y, hi_y) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
        (
            [cell(lo_x, px, -1.0), cell(lo_y, py, -1.0)],
            [cell(hi_x, px, 1.0), cell(hi_y, py, 1.0)],
        )
    }

    /// Rasterise into one pixel's n × n samples (`positions` and
    /// `samples` of that pixel): each sample the triangle covers takes it
    /// where its depth key is larger (nearer), or equal with a smaller id.
    fn rasterise(
        &self,
        px: usize,
        py: usize,
        n: usize,
        positions: &[(f64, f64)],
        samples: &mut [(u32, f64)],
    ) {
        let ([i0, j0], [i1, j1]) = self.sample_cells(px, py, n);
        for j in j0..=j1 {
            for k in j * n + i0..=j * n + i1 {
                let (x, y) = positions[k];
                if let Some(key) = self.test(x, y) {
                    let slot = &mut samples[k];
                    if key > slot.1 || (key == slot.1 && self.id < slot.0) {
                        *slot = (self.id, key);
                    }
                }
            }
        }
    }

    /// The depth key at (x, y) if the point is inside.
    #[inline]
    fn test(&self, x: f64, y: f64) -> Option<f64> {
        let [a, b, c] = self.xy;
        let e = |p: [f64; 2], q: [f64; 2]| (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0]);
        let w0 = e(b, c);
        let w1 = e(c, a);
        let w2 = e(a, b);
        if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
            return None;
        }
        Some((w0 * self.key[0] + w1 * self.key[1] + w2 * self.key[2]) * self.inv_area)
    }
}

fn depth_of_key(projection: Projection, key: f64) -> f64 {
    match projection {
        Projection::Perspective { .. } => 1.0 / key,
        Projection::Orthographic { .. } => -key,
    }
}

/// Project every triangle, clipping at the near plane; with `cull`, but
/// the back faces of closed solids, which no sample can see (see
/// [`super::solids`]).
fn screen_triangles(scene: &Scene, cull: bool) -> Vec<ScreenTri> {
    let cam = &scene.camera;
    let hidden = if cull {
        scene
            .solids
            .hidden_back_faces(cam, &scene.positions, &scene.triangles, &scene.face_normals)
    } else {
        vec![false; scene.triangles.len()]
    };
    let key = |z: f64| match cam.projection {
        Projection::Perspective { .. } => 1.0 / z,
        Projection::Orthographic { .. } => -z,
    };
    let (w, h) = (cam.width as f64, cam.height as f64);
    let cam_space: Vec<DVec3> = scene
        .positions
        .par_iter()
        .map(|p| cam.to_camera(p.as_dvec3()))
        .collect();
    // A triangle gives at most two on screen (a quad clipped at the near
    // plane, as a fan): no allocation per triangle.
    let build = |id: u32, c: [DVec3; 3], out: &mut [Option<ScreenTri>; 2]| {
        let corner = scene.positions[scene.triangles[id as usize][0] as usize].as_dvec3();
        let facing = scene.face_normals[id as usize]
            .as_dvec3()
            .dot(cam.view_direction(corner));
        let front = facing > 0.0;
        let may_show = scene
            .solids
            .outward_of(id as usize)
            .is_none_or(|outward| outward * facing > 0.0);
        let mut xy = [[0.0; 2]; 3];
        let mut k = [0.0; 3];
        for i in 0..3 {
            let (x, y, z) = cam
                .project_camera(c[i])
                .unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            xy[i] = [x, y];
            k[i] = key(z);
        }
        let area = (xy[1][0] - xy[0][0]) * (xy[2][1] - xy[0][1])
            - (xy[1][1] - xy[0][1]) * (xy[2][0] - xy[0][0]);
        if area.is_nan() || area.abs() <= 1e-12 {
            return;
        }
        if area < 0.0 {
            xy.swap(1, 2);
            k.swap(1, 2);
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in xy {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        if x1 < 0.0 || y1 < 0.0 || x0 > w || y0 > h {
            return;
        }
        let slot = if out[0].is_none() { 0 } else { 1 };
        out[slot] = Some(ScreenTri {
            xy,
            key: k,
            inv_area: 1.0 / area.abs(),
            id,
            front,
            may_show,
            bbox: [
                x0.floor().max(0.0) as i64,
                y0.floor().max(0.0) as i64,
                (x1.floor() as i64).min(cam.width as i64 - 1),
                (y1.floor() as i64).min(cam.height as i64 - 1),
            ],
        });
    };
    let near = cam.znear;
    scene
        .triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(id, t)| {
            let c = t.map(|v| cam_space[v as usize]);
            let mut out = [None, None];
            if hidden[id] {
                return out.into_iter().flatten();
            }
            let inside = c.iter().filter(|p| p.z >= near).count();
            if inside == 3 {
                build(id as u32, c, &mut out);
            } else if inside > 0 {
                // Sutherland–Hodgman against z = near, then a fan.
                let mut poly = Vec::with_capacity(4);
                for i in 0..3 {
                    let (p, q) = (c[i], c[(i + 1) % 3]);
                    if p.z >= near {
                        poly.push(p);
                    }
                    if (p.z >= near) != (q.z >= near) {
                        let t = (near - p.z) / (q.z - p.z);
                        let mut m = p + (q - p) * t;
                        m.z = near;
                        poly.push(m);
                    }
                }
                for i in 1..poly.len().saturating_sub(1) {
                    build(id as u32, [poly[0], poly[i], poly[i + 1]], &mut out);
                }
            }
            out.into_iter().flatten()
        })
        .collect()
}

/// A sample's shading, triangle and depth key, or None where it sees
/// nothing.
type ShadedSample = Option<(Shaded, u32, f64)>;

/// The light of a pixel's samples that land in the face strips the fillets
/// replace ([`FaceStrips::cut_away`]), each shaded at its own position.
/// Pixels shaded smooth (`smooth`) are not asked: there the strips are as
/// bright as the rest of the pixel, which the composite takes for them
/// when no sample tells otherwise.
#[derive(Clone, Copy, Debug, Default)]
struct StripLight {
    rgb: [f64; 3],
    count: usize,
}

impl StripLight {
    fn of_set(strips: &FaceStrips, shaded: &[ShadedSample]) -> StripLight {
        let mut out = StripLight::default();
        for (s, id, _) in shaded.iter().flatten() {
            if strips.cut_away(*id, s.hit) {
                for c in 0..3 {
                    out.rgb[c] += s.rgb[c];
                }
                out.count += 1;
            }
        }
        out
    }

    /// Their mean radiance, if any sample landed in a strip.
    fn mean(&self) -> Option<[f32; 3]> {
        (self.count > 0).then(|| self.rgb.map(|v| (v / self.count as f64) as f32))
    }
}

/// One shaded sample.
#[derive(Clone)]
struct Shaded {
    rgb: [f64; 3],
    /// Bit i set when light i reaches the point (first 64 lights).
    lit: u64,
    /// Bit i set when light i would reach the point but for shadows: it
    /// lies in front of the shading normal, or it sends nothing here (a
    /// spot light's cone ends here as sharply as a shadow may).
    facing: u64,
    normal: DVec3,
    /// The shaded point, for the strips' light ([`StripLight`]).
    hit: DVec3,
}

/// What a pixel's base samples agreed on about the lights (the first 64):
/// bit i of `known` set when every base sample saw light i the same way,
/// bit i of `lit` then telling which way. A finer sample of the pixel casts
/// shadow rays only to the other lights: a shadow boundary of one light
/// does not make the others' rays worth casting again.
#[derive(Clone, Copy, Debug, PartialEq)]
struct KnownLights {
    lit: u64,
    known: u64,
}

impl KnownLights {
    /// Nothing known: every light casts a ray.
    const NONE: KnownLights = KnownLights { lit: 0, known: 0 };

    /// What every one of `shaded` agrees on.
    fn agreed(shaded: &[ShadedSample]) -> KnownLights {
        let mut samples = shaded.iter().flatten();
        let Some((first, _, _)) = samples.next() else {
            return KnownLights::NONE;
        };
        let differ = samples.fold(0u64, |d, (s, _, _)| d | (s.lit ^ first.lit));
        KnownLights {
            lit: first.lit,
            known: !differ,
        }
    }
}

/// What shading a sample reads: the scene, its BVH for shadow rays, and
/// its materials prepared for the BSDF.
#[derive(Clone, Copy)]
struct Shader<'a> {
    scene: &'a Scene,
    bvh: &'a Bvh,
    prepared: &'a [Prepared],
    strips: &'a FaceStrips,
}

/// Shade triangle `tri` where the ray through (x, y) meets it.
fn shade(sh: Shader, tri: u32, x: f64, y: f64) -> Shaded {
    shade_lit(sh, tri, x, y, KnownLights::NONE)
}

/// Pixel (px, py)'s n × n raster samples (triangle, depth key), as
/// [`raster_pixel`] gives them.
#[derive(Clone, Copy)]
struct PixelSamples<'a> {
    raster: &'a [(u32, f64)],
    px: usize,
    py: usize,
    n: usize,
}

/// Shade each of a pixel's samples that a triangle covers, with the
/// lights in `known` not traced.
fn shade_samples(sh: Shader, set: PixelSamples, known: KnownLights) -> Vec<ShadedSample> {
    (0..set.raster.len())
        .map(|k| shade_sample(sh, set, k, known))
        .collect()
}

/// Sample k of [`shade_samples`].
fn shade_sample(sh: Shader, set: PixelSamples, k: usize, known: KnownLights) -> ShadedSample {
    let (id, key) = set.raster[k];
    (id != u32::MAX).then(|| {
        let (x, y) = sample_position(set.px, set.py, k, set.n);
        (shade_lit(sh, id, x, y, known), id, key)
    })
}

/// [`shade_samples`] for a fine n × n set (n even), tracing fewer shadow
/// rays where a light's visibility is plain from its neighbours. The set
/// is read as (n/2) × (n/2) blocks of 2 × 2 samples. Each block's first
/// sample is shaded in full. The other three take a light's visibility
/// from it without a ray when they see the same triangle and the block's
/// and its eight neighbour blocks' first samples all agree on that light
/// (all reached, or all in front of it and shadowed): a shadow boundary
/// that crosses the block puts a disagreeing first sample beside it, so
/// the rays go where the boundary is. Every sample is still shaded at its
/// own position; only its shadow rays are spared.
fn shade_fine(sh: Shader, set: PixelSamples, known: KnownLights) -> Vec<ShadedSample> {
    let scene = sh.scene;
    let n = set.n;
    if n % 2 != 0 || n < 4 || scene.lights.is_empty() {
        return shade_samples(sh, set, known);
    }
    let blocks = n / 2;
    // A block's first sample: its top-left one, but in the last column
    // (row) of blocks its right (bottom) one, so that the first samples
    // reach the grid's every side and each other sample lies between them.
    let offset = |b: usize| usize::from(b + 1 == blocks);
    let first = |bi: usize, bj: usize| (2 * bj + offset(bj)) * n + 2 * bi + offset(bi);
    // The block's three others.
    let others = |bi: usize, bj: usize| {
        let k = first(bi, bj);
        [(0, 0), (1, 0), (0, 1), (1, 1)]
            .map(|(i, j)| (2 * bj + j) * n + 2 * bi + i)
            .into_iter()
            .filter(move |&o| o != k)
    };
    let mut out: Vec<ShadedSample> = vec![None; n * n];
    let shade_at = |k: usize, known: KnownLights| shade_sample(sh, set, k, known);
    for bj in 0..blocks {
        for bi in 0..blocks {
            let k = first(bi, bj);
            out[k] = shade_at(k, known);
        }
    }
    for bj in 0..blocks {
        for bi in 0..blocks {
            let Some((own, own_id, _)) = &out[first(bi, bj)] else {
                // Nothing seen at the first sample: the others alone.
                for k in others(bi, bj) {
                    out[k] = shade_at(k, known);
                }
                continue;
            };
            // Lights every neighbouring first sample agrees on with this
            // one: all reached, or all in front of it and shadowed.
            let (mut all_lit, mut all_dark) = (own.lit, own.facing & !own.lit);
            for nj in bj.saturating_sub(1)..(bj + 2).min(blocks) {
                for ni in bi.saturating_sub(1)..(bi + 2).min(blocks) {
                    match &out[first(ni, nj)] {
                        Some((s, _, _)) => {
                            all_lit &= s.lit;
                            all_dark &= s.facing & !s.lit;
                        }
                        None => (all_lit, all_dark) = (0, 0),
                    }
                }
            }
            // (Lights already known agree with it as they are, and lights
            // past the scene's have neither bit.)
            let agreed = all_lit | all_dark;
            let (own_id, own_lit) = (*own_id, own.lit);
            for k in others(bi, bj) {
                let same = one_plane(scene, set.raster[k].0, own_id);
                let k_known = if same {
                    KnownLights {
                        lit: (known.lit & known.known) | (own_lit & agreed),
                        known: known.known | agreed,
                    }
                } else {
                    known
                };
                out[k] = shade_at(k, k_known);
            }
        }
    }
    out
}

/// Whether triangles `a` and `b` lie in one plane, facing the same way
/// (the same triangle, or another piece of one flat face): two samples a
/// few fine-sample spacings apart on screen are then as near in space as
/// on one triangle, and see the lights alike unless a shadow boundary
/// passes between them. Within 1e-6 in the normals' cosine (about 0.08°,
/// the normals being float32) and 1e-6 of the scene's size off the plane.
fn one_plane(scene: &Scene, a: u32, b: u32) -> bool {
    if a == b {
        return true;
    }
    if a == u32::MAX || b == u32::MAX {
        return false;
    }
    let na = scene.face_normals[a as usize].as_dvec3();
    let corner = scene.positions[scene.triangles[a as usize][0] as usize].as_dvec3();
    scene.in_plane(b, na, corner) && na.dot(scene.face_normals[b as usize].as_dvec3()) > 0.0
}

/// Lights (by index modulo this) that keep their own last occluder.
const SHADOW_CACHE_LIGHTS: usize = 16;

thread_local! {
    /// Per worker thread and light, the triangle that blocked its last
    /// shadow ray: tried first by the next (see
    /// [`Bvh::occluded_remembering`]; it changes the work, not the answer,
    /// so renders stay independent of the thread count).
    static LAST_OCCLUDER: std::cell::RefCell<[Occluder; SHADOW_CACHE_LIGHTS]> =
        const { std::cell::RefCell::new([Occluder::NONE; SHADOW_CACHE_LIGHTS]) };
}

/// [`shade`], with some lights' visibility known (`known`): only the
/// others cast a shadow ray.
fn shade_lit(sh: Shader, tri: u32, x: f64, y: f64, known: KnownLights) -> Shaded {
    let Shader {
        scene,
        bvh,
        prepared,
        ..
    } = sh;
    let cam = &scene.camera;
    let (o, d) = cam.ray(x, y);
    let [ia, ib, ic] = scene.triangles[tri as usize];
    let (a, b, c) = (
        scene.positions[ia as usize].as_dvec3(),
        scene.positions[ib as usize].as_dvec3(),
        scene.positions[ic as usize].as_dvec3(),
    );
    // Möller–Trumbore without bounds: the sample is inside by rasterisation.
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    let (mut u, mut v) = (1.0 / 3.0, 1.0 / 3.0);
    if det.abs() > 1e-300 {
        let s = o - a;
        u = (s.dot(p) / det).clamp(0.0, 1.0);
        v = (d.dot(s.cross(e1)) / det).clamp(0.0, 1.0 - u);
    }
    let hit = a + u * e1 + v * e2;
    let mut ng = scene.face_normals[tri as usize].as_dvec3();
    let mut n = match (
        scene.normals[ia as usize],
        scene.normals[ib as usize],
        scene.normals[ic as usize],
    ) {
        (Some(na), Some(nb), Some(nc)) => {
            ((1.0 - u - v) * na.as_dvec3() + u * nb.as_dvec3() + v * nc.as_dvec3())
                .try_normalize()
                .unwrap_or(ng)
        }
        _ => ng,
    };
    let view = -d;
    if ng.dot(view) < 0.0 {
        ng = -ng;
        n = -n;
    }
    let m = scene.tri_material[tri as usize] as usize;
    let material = &scene.materials[m];
    let nv = n.dot(view);
    let textured;
    let mut rgb = material.emission;
    let here = match scene.material_textures.get(m) {
        Some(t) if t.any() => match scene.material_at(m, tri, u, v) {
            Some(at) => {
                textured = prepared[m].at(material, &at);
                rgb = at.emission;
                &textured
            }
            None => &prepared[m],
        },
        _ => &prepared[m],
    };
    let setup = here.setup(nv);
    let (mut lit, mut facing) = (0u64, 0u64);
    let bit = |i: usize| if i < 64 { 1u64 << i } else { 0 };
    let eps = 1e-6 * scene.extent + 1e-7 * hit.abs().max_element();
    for (i, light) in scene.lights.iter().enumerate() {
        let Some(inc) = light.incident(hit) else {
            facing |= bit(i);
            continue;
        };
        let l = inc.to_light;
        let nl = n.dot(l);
        if nl <= 0.0 {
            continue;
        }
        facing |= bit(i);
        let side = if ng.dot(l) >= 0.0 { 1.0 } else { -1.0 };
        let origin = hit + ng * (side * eps);
        let reach = if inc.distance.is_finite() {
            inc.distance - 2.0 * eps
        } else {
            f64::INFINITY
        };
        let occluded = if i < 64 && known.known & (1 << i) != 0 {
            known.lit & (1 << i) == 0
        } else {
            LAST_OCCLUDER.with(|cache| {
                let mut cache = cache.borrow_mut();
                let last = &mut cache[i % SHADOW_CACHE_LIGHTS];
                bvh.occluded_remembering(origin, l, reach, &[tri], last)
            })
        };
        if occluded {
            continue;
        }
        if i < 64 {
            lit |= 1 << i;
        }
        let h = (l + view).normalize();
        let f = setup.eval_cos(nl, nv, n.dot(h), h.dot(l));
        for ch in 0..3 {
            rgb[ch] += f[ch] * inc.irradiance[ch];
        }
    }
    Shaded {
        rgb,
        lit,
        facing,
        normal: n,
        hit,
    }
}

/// Whether a shadow boundary may cross the pixel: of the samples that a
/// light would reach but for shadows, some see it and some do not.
/// Samples that disagree only because a light lies behind one of them (a
/// triangle turned away from it) need no finer samples: each triangle's
/// mean over its own samples, times its exact area, already holds that.
fn shadow_boundary(shaded: &[ShadedSample]) -> bool {
    let (mut seen, mut hidden) = (0u64, 0u64);
    for (s, _, _) in shaded.iter().flatten() {
        seen |= s.lit;
        hidden |= s.facing & !s.lit;
    }
    seen & hidden != 0
}

/// Relative spread of one triangle's shading over a pixel's base samples
/// above which its mean there is not trusted: the pixel is shaded at every
/// fine sample instead. Stratified samples integrate a smooth gradient
/// well, but a sharp glossy highlight that peaks or ends inside the pixel,
/// sampled by the few base samples on one side of a geometry edge, is off
/// by a few percent.
const STEEP_SPREAD: f64 = 0.1;

/// Whether the shading of one triangle changes by more than STEEP_SPREAD
/// of its mean over a pixel's base samples.
fn steep(shaded: &[ShadedSample]) -> bool {
    // Called for every covered pixel: no allocation. Each triangle's
    // samples are visited from its first one, in sample order.
    let luminance = |s: &Shaded| s.rgb[0] + s.rgb[1] + s.rgb[2];
    shaded.iter().enumerate().any(|(i, sample)| {
        let Some((_, id, _)) = sample else {
            return false;
        };
        if shaded[..i]
            .iter()
            .flatten()
            .any(|(_, other, _)| other == id)
        {
            return false; // counted from its first sample
        }
        let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
        for (s, _, _) in shaded[i..]
            .iter()
            .flatten()
            .filter(|(_, other, _)| other == id)
        {
            let y = luminance(s);
            lo = lo.min(y);
            hi = hi.max(y);
            sum += y;
            n += 1;
        }
        n > 1 && hi - lo > STEEP_SPREAD * (sum / n as f64)
    })
}

/// The id seen most often in `ids` (non-empty; the least such id on a
/// tie), sorting them.
fn most_seen(ids: &mut [u32]) -> u32 {
    ids.sort_unstable();
    let (mut best, mut best_run, mut run) = (ids[0], 0usize, 0usize);
    for i in 0..ids.len() {
        run = if i > 0 && ids[i] == ids[i - 1] {
            run + 1
        } else {
            1
        };
        if run > best_run {
            best_run = run;
            best = ids[i];
        }
    }
    best
}

/// [`most_seen`] of the triangles of a pixel's raster samples, counted in
/// place where they are at most CONTINUOUS_MAX (always, in a pixel that is
/// not mixed).
fn most_seen_of(raster: &[(u32, f64)]) -> u32 {
    let mut counts = [(u32::MAX, 0usize); CONTINUOUS_MAX];
    let mut distinct = 0;
    for &(id, _) in raster {
        match counts[..distinct].iter_mut().find(|c| c.0 == id) {
            Some(c) => c.1 += 1,
            None if distinct < CONTINUOUS_MAX => {
                counts[distinct] = (id, 1);
                distinct += 1;
            }
            None => {
                let mut ids: Vec<u32> = raster.iter().map(|s| s.0).collect();
                return most_seen(&mut ids);
            }
        }
    }
    // The most seen; on a tie the least id, as `most_seen`.
    let (mut best, mut best_count) = (u32::MAX, 0);
    for &(id, count) in &counts[..distinct] {
        if count > best_count || (count == best_count && id < best) {
            (best, best_count) = (id, count);
        }
    }
    best
}

/// Most distinct triangles a pixel's base samples may see and still be
/// taken as one continuous surface.
const CONTINUOUS_MAX: usize = 8;

/// Whether segment p → q meets the closed unit pixel square at (px, py)
/// (Liang–Barsky clipping).
fn segment_meets_pixel(p: [f64; 2], q: [f64; 2], px: f64, py: f64) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (start, d, lo) in [(p[0], q[0] - p[0], px), (p[1], q[1] - p[1], py)] {
        if d == 0.0 {
            if start < lo || start > lo + 1.0 {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo - start) / d, (lo + 1.0 - start) / d);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    t0 <= t1
}

/// Whether the triangles a pixel's base samples see (`raster`, every
/// sample covered, by at most CONTINUOUS_MAX triangles: the set T) make one
/// continuous piece of surface over the whole pixel, which the base
/// samples then resolve as they do one triangle (a pixel that only the
/// triangulation of a face crosses: a cap's diagonals, the strips of a
/// smooth-shaded cylinder). `candidates` are the screen triangles that
/// overlap the pixel. It holds when
/// - every edge of T's triangles that meets the pixel is shared by two of
///   them, lying on its two sides on screen, with the same two vertices of
///   the file (so the same normals: the shading is continuous across it)
///   and, without normals, in one plane; so T's union covers the pixel,
///   with no boundary inside it;
/// - they are of one material and face the camera alike (double-sided
///   shading turns every one the same way);
/// - every other candidate lies behind all of T's planes over the whole
///   pixel (its depth key's largest value at the pixel's corners below the
///   least of theirs), so that none shows through, even where no sample
///   falls (a visible sliver between samples keeps the pixel exact).
fn continuous_surface(
    scene: &Scene,
    screen: &[ScreenTri],
    candidates: &[u32],
    raster: &[(u32, f64)],
    px: usize,
    py: usize,
) -> bool {
    let mut ids = [u32::MAX; CONTINUOUS_MAX];
    let mut count = 0;
    for &(id, _) in raster {
        if id == u32::MAX {
            return false;
        }
        if !ids[..count].contains(&id) {
            if count == CONTINUOUS_MAX {
                return false;
            }
            ids[count] = id;
            count += 1;
        }
    }
    let ids = &ids[..count];
    let material = scene.tri_material[ids[0] as usize];
    // How T's first screen triangle faces the camera; the others must alike.
    let mut front = None;
    let mut members = [0u32; 2 * CONTINUOUS_MAX];
    let mut held = 0;
    let (fx, fy) = (px as f64, py as f64);
    let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
    let mut farthest = f64::INFINITY;
    for &c in candidates {
        let st = &screen[c as usize];
        if ids.contains(&st.id) {
            if held == members.len() || *front.get_or_insert(st.front) != st.front {
                return false;
            }
            if scene.tri_material[st.id as usize] != material {
                return false;
            }
            members[held] = c;
            held += 1;
            let key = st.cover(fx, fy).key;
            for (x, y) in corners {
                farthest = farthest.min(key.a * x + key.b * y + key.c);
            }
        }
    }
    let members = &members[..held];
    // Every screen edge of T inside the pixel is an interior edge of T.
    let flat = members.iter().any(|&m| {
        scene.triangles[screen[m as usize].id as usize]
            .iter()
            .any(|&v| scene.normals[v as usize].is_none())
    });
    for &m in members {
        let st = &screen[m as usize];
        for i in 0..3 {
            let (p, q) = (st.xy[i], st.xy[(i + 1) % 3]);
            if !segment_meets_pixel(p, q, fx, fy) {
                continue;
            }
            let shared = members.iter().any(|&o| {
                let other = &screen[o as usize];
                if other.id == st.id {
                    return false;
                }
                // The same edge, the other way round: the other side.
                let opposite = (0..3).any(|j| other.xy[j] == q && other.xy[(j + 1) % 3] == p);
                if !opposite {
                    return false;
                }
                let (a, b) = (
                    &scene.triangles[st.id as usize],
                    &scene.triangles[other.id as usize],
                );
                let same_vertices = a.iter().filter(|v| b.contains(v)).count() >= 2;
                let same_plane = !flat
                    || scene.face_normals[st.id as usize]
                        .as_dvec3()
                        .dot(scene.face_normals[other.id as usize].as_dvec3())
                        > 1.0 - 1e-9;
                same_vertices && same_plane
            });
            if !shared {
                return false;
            }
        }
    }
    // Every other candidate behind T over the whole pixel.
    candidates.iter().all(|&c| {
        let st = &screen[c as usize];
        if ids.contains(&st.id) {
            return true;
        }
        let key = st.cover(fx, fy).key;
        corners
            .iter()
            .all(|&(x, y)| key.a * x + key.b * y + key.c < farthest)
    })
}

/// The base samples a smooth pixel is shaded at: 2 × 2 of its n × n, at
/// strata s and n − 1 − s along each axis, s the stratum nearest the
/// two-point Gauss rule's ½ ± 1/(2√3) (so the four are symmetric about the
/// pixel's centre and their mean is exact for shading linear across it).
/// For n = 4 they are the corner strata. None below n = 4, where they
/// would be most of the samples.
fn smooth_subset(n: usize) -> Option<[usize; 4]> {
    if n < 4 {
        return None;
    }
    let s = ((n as f64) * (0.5 - 0.5 / 3f64.sqrt()) - 0.5)
        .round()
        .max(0.0) as usize;
    let t = n - 1 - s;
    Some([s * n + s, s * n + t, t * n + s, t * n + t])
}

/// The largest relative spread of shading over the subset samples of a
/// pixel and its eight neighbours (36 samples over 3 × 3 pixels) at which
/// the pixel's own four stand for its n × n. There the shading changes by
/// about a third of this across one pixel, and the four samples'
/// symmetric mean is exact for a linear change; what is left is their
/// jitter, each up to 1/8 pixel from its stratum's centre, which moves the
/// pair of means by at most 2 · (1/8)√2 · 5%/3 ≈ 0.6% of the pixel's value
/// (0.15% at most on the comparison scenes and the spur gear).
const SMOOTH_SPREAD: f64 = 0.05;

/// A pixel's subset samples (`smooth_subset`), shaded in full; None for
/// a pixel where no base sample sees anything.
type Subset = Option<[ShadedSample; 4]>;

/// The subset samples of a tile's pixels and of the ring of pixels around
/// it, the ring's computed when a smooth test needs them (from the
/// neighbouring tile's triangles, exactly as that tile computes them).
struct TileSubsets {
    /// Pixel position of the window's corner: the tile's, less one.
    x0: isize,
    y0: isize,
    /// The window's width: the tile's plus two.
    w: usize,
    slots: Vec<Option<Subset>>,
}

impl TileSubsets {
    fn slot(&self, px: isize, py: isize) -> usize {
        (py - self.y0) as usize * self.w + (px - self.x0) as usize
    }
}

/// Whether every sample of `window` (a pixel's subset and its
/// neighbours') sees a surface, they agree on every light (each reached
/// by all or by none, and in front of all or of none), and their shading
/// spreads by at most SMOOTH_SPREAD of its mean.
fn agree<'a>(window: impl Iterator<Item = &'a Subset>) -> bool {
    let mut first: Option<(u64, u64)> = None;
    let (mut lo, mut hi, mut sum, mut count) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    for subset in window {
        let Some(samples) = subset else {
            return false;
        };
        for sample in samples {
            let Some((s, _, _)) = sample else {
                return false;
            };
            match first {
                None => first = Some((s.lit, s.facing)),
                Some(lights) if lights != (s.lit, s.facing) => return false,
                Some(_) => {}
            }
            let y = s.rgb[0] + s.rgb[1] + s.rgb[2];
            lo = lo.min(y);
            hi = hi.max(y);
            sum += y;
            count += 1;
        }
    }
    count > 0 && hi - lo <= SMOOTH_SPREAD * (sum / count as f64)
}

/// Whether pixel (px, py) is smooth: the subset samples of it and of its
/// eight neighbours (all in the frame) satisfy [`agree`]. `ring` gives
/// the subset of a pixel outside the tile, asked for only once the tile's
/// own pixels of the window agree. A shadow boundary or a highlight that
/// crosses the pixel between its own four samples crosses a neighbour's
/// too, so such a pixel is not taken as smooth; a shadow or highlight
/// smaller than the samples' spacing (half a pixel) that falls between
/// all 36 can be missed, as one smaller than the base samples' can be by
/// every pixel. The pixel's own triangle test (one triangle at every base
/// sample) is the caller's.
fn smooth(
    subsets: &mut TileSubsets,
    (px, py): (usize, usize),
    (width, height): (usize, usize),
    mut ring: impl FnMut(usize, usize) -> Subset,
) -> bool {
    let (px, py) = (px as isize, py as isize);
    if px == 0 || py == 0 || px + 1 >= width as isize || py + 1 >= height as isize {
        return false;
    }
    let window: [(isize, isize); 9] =
        std::array::from_fn(|i| (px - 1 + i as isize % 3, py - 1 + i as isize / 3));
    let in_tile = window
        .iter()
        .filter_map(|&(x, y)| subsets.slots[subsets.slot(x, y)].as_ref());
    if !agree(in_tile) {
        return false;
    }
    for &(x, y) in &window {
        let k = subsets.slot(x, y);
        if subsets.slots[k].is_none() {
            subsets.slots[k] = Some(ring(x as usize, y as usize));
        }
    }
    agree(
        window
            .iter()
            .filter_map(|&(x, y)| subsets.slots[subsets.slot(x, y)].as_ref()),
    )
}

/// One pixel's face-pass outputs.
struct PixelOut {
    radiance: [f32; 3],
    coverage: f32,
    depth: f32,
    normal: [f32; 3],
    face_id: u32,
    strip: Option<[f32; 3]>,
}

/// A pixel crossed by geometry edges or a shadow boundary, with exact
/// coverage ([`coverage::visible_parts`]): each visible triangle's area
/// times its mean shading over the samples that see it. The samples are
/// `base` (shaded base samples) when given, else the n1 × n1 fine samples,
/// shaded here (a shadow boundary). A triangle that no sample sees is
/// shaded at the centroid of its visible part. None when the pixel has too
/// many triangles to solve exactly.
#[allow(clippy::too_many_arguments)]
fn exact_pixel(
    sh: Shader,
    screen: &[ScreenTri],
    bin: &[u32],
    px: usize,
    py: usize,
    base: Option<&[ShadedSample]>,
    n1: usize,
    known: KnownLights,
) -> Option<PixelOut> {
    let scene = sh.scene;
    let (fx, fy) = (px as f64, py as f64);
    let covers: Vec<CoverTri> = bin
        .iter()
        .map(|&t| screen[t as usize].cover(fx, fy))
        .collect();
    let parts = coverage::visible_parts(&covers)?;
    let fine;
    let samples: &[ShadedSample] = match base {
        Some(b) => b,
        None => {
            let raster = raster_pixel(screen, bin, px, py, n1);
            let set = PixelSamples {
                raster: &raster,
                px,
                py,
                n: n1,
            };
            fine = shade_fine(sh, set, known);
            &fine
        }
    };
    // Per triangle id: visible area, area-weighted centroid, and the sum
    // and count of its samples' shading.
    struct Part {
        id: u32,
        area: f64,
        centroid: [f64; 2],
        key: f64,
        rgb: [f64; 3],
        normal: DVec3,
        count: usize,
        nearest: f64,
    }
    let mut by_id: Vec<Part> = Vec::new();
    for v in &parts {
        let id = covers[v.index].id;
        let key = covers[v.index].key;
        let key_at = key.a * v.centroid[0] + key.b * v.centroid[1] + key.c;
        match by_id.iter_mut().find(|p| p.id == id) {
            Some(p) => {
                let total = p.area + v.area;
                for i in 0..2 {
                    p.centroid[i] = (p.centroid[i] * p.area + v.centroid[i] * v.area) / total;
                }
                p.area = total;
                p.key = p.key.max(key_at);
            }
            None => by_id.push(Part {
                id,
                area: v.area,
                centroid: v.centroid,
                key: key_at,
                rgb: [0.0; 3],
                normal: DVec3::ZERO,
                count: 0,
                nearest: f64::INFINITY,
            }),
        }
    }
    let projection = scene.camera.projection;
    for (s, id, key) in samples.iter().flatten() {
        if let Some(p) = by_id.iter_mut().find(|p| p.id == *id) {
            for c in 0..3 {
                p.rgb[c] += s.rgb[c];
            }
            p.normal += s.normal;
            p.count += 1;
            p.nearest = p.nearest.min(depth_of_key(projection, *key));
        }
    }
    let (mut rgb, mut normal, mut covered) = ([0.0f64; 3], DVec3::ZERO, 0.0f64);
    let (mut depth, mut face_id, mut largest) = (f64::INFINITY, 0u32, 0.0f64);
    for p in &mut by_id {
        if p.count == 0 {
            let (x, y) = (fx + p.centroid[0], fy + p.centroid[1]);
            let s = shade(sh, p.id, x, y);
            p.rgb = s.rgb;
            p.normal = s.normal;
            p.count = 1;
            p.nearest = depth_of_key(projection, p.key);
        }
        let k = p.count as f64;
        for c in 0..3 {
            rgb[c] += p.area * p.rgb[c] / k;
        }
        normal += p.area * p.normal / k;
        covered += p.area;
        depth = depth.min(p.nearest);
        if p.area > largest {
            largest = p.area;
            face_id = p.id + 1;
        }
    }
    if by_id.is_empty() {
        return Some(PixelOut {
            radiance: [0.0; 3],
            coverage: 0.0,
            depth: f32::INFINITY,
            normal: [0.0; 3],
            face_id: 0,
            strip: None,
        });
    }
    let nm = normal.try_normalize().unwrap_or(DVec3::ZERO);
    Some(PixelOut {
        radiance: rgb.map(|v| v as f32),
        coverage: covered.min(1.0) as f32,
        depth: depth as f32,
        normal: [nm.x as f32, nm.y as f32, nm.z as f32],
        face_id,
        strip: StripLight::of_set(sh.strips, samples).mean(),
    })
}

/// Rasterise `tris` (indices into `screen`) at the n × n samples of pixel
/// (px, py): the visible triangle and depth key of each sample.
fn raster_pixel(
    screen: &[ScreenTri],
    tris: &[u32],
    px: usize,
    py: usize,
    n: usize,
) -> Vec<(u32, f64)> {
    let mut out = vec![(u32::MAX, f64::NEG_INFINITY); n * n];
    let (pxi, pyi) = (px as i64, py as i64);
    let positions: Vec<(f64, f64)> = (0..n * n).map(|k| sample_position(px, py, k, n)).collect();
    for &t in tris {
        let st = &screen[t as usize];
        if pxi < st.bbox[0] || pxi > st.bbox[2] || pyi < st.bbox[1] || pyi > st.bbox[3] {
            continue;
        }
        st.rasterise(px, py, n, &positions, &mut out);
    }
    out
}

/// Sample k of [`raster_pixel`] alone: the triangle of `tris` and the
/// depth key that it sees.
fn raster_sample(
    screen: &[ScreenTri],
    tris: &[u32],
    px: usize,
    py: usize,
    k: usize,
    n: usize,
) -> (u32, f64) {
    let mut out = (u32::MAX, f64::NEG_INFINITY);
    let (pxi, pyi) = (px as i64, py as i64);
    let (x, y) = sample_position(px, py, k, n);
    for &t in tris {
        let st = &screen[t as usize];
        if pxi < st.bbox[0] || pxi > st.bbox[2] || pyi < st.bbox[1] || pyi > st.bbox[3] {
            continue;
        }
        if let Some(key) = st.test(x, y) {
            if key > out.1 || (key == out.1 && st.id < out.0) {
                out = (st.id, key);
            }
        }
    }
    out
}

/// One tile's base raster, triangle by triangle: per pixel the n × n
/// samples' (triangle, depth key), whether a front-facing triangle overlaps
/// the pixel without winning a sample, and the triangles overlapping the
/// pixel (the candidates for a finer raster).
struct TileRaster {
    /// Per pixel (row-major in the tile) its n × n samples, contiguous.
    samples: Vec<(u32, f64)>,
    /// n × n.
    per_pixel: usize,
    missed: Vec<bool>,
    candidates: Vec<Vec<u32>>,
}

impl TileRaster {
    /// The samples of the tile's pixel `local`.
    fn pixel(&self, local: usize) -> &[(u32, f64)] {
        &self.samples[local * self.per_pixel..(local + 1) * self.per_pixel]
    }
}

fn raster_tile(
    screen: &[ScreenTri],
    bin: &[u32],
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    n: usize,
) -> TileRaster {
    let nn = n * n;
    let mut samples = vec![(u32::MAX, f64::NEG_INFINITY); w * h * nn];
    let mut candidates: Vec<Vec<u32>> = vec![Vec::new(); w * h];
    // Sample positions, filled for a pixel when a triangle first reaches it.
    let mut positions = vec![(0.0, 0.0); w * h * nn];
    let mut placed = vec![false; w * h];
    for &t in bin {
        let st = &screen[t as usize];
        let (xa, xb) = (
            st.bbox[0].max(x0 as i64),
            st.bbox[2].min((x0 + w) as i64 - 1),
        );
        let (ya, yb) = (
            st.bbox[1].max(y0 as i64),
            st.bbox[3].min((y0 + h) as i64 - 1),
        );
        if xb < xa || yb < ya {
            continue;
        }
        for py in ya as usize..=yb as usize {
            for px in xa as usize..=xb as usize {
                if !st.overlaps_pixel(px as f64, py as f64) {
                    continue;
                }
                let local = (py - y0) * w + (px - x0);
                let span = local * nn..(local + 1) * nn;
                if !placed[local] {
                    placed[local] = true;
                    for (k, p) in positions[span.clone()].iter_mut().enumerate() {
                        *p = sample_position(px, py, k, n);
                    }
                }
                candidates[local].push(t);
                st.rasterise(px, py, n, &positions[span.clone()], &mut samples[span]);
            }
        }
    }
    let missed = (0..w * h)
        .map(|i| {
            let pixel = &samples[i * nn..(i + 1) * nn];
            candidates[i].iter().any(|&t| {
                let st = &screen[t as usize];
                st.may_show && !pixel.iter().any(|s| s.0 == st.id)
            })
        })
        .collect();
    TileRaster {
        samples,
        per_pixel: nn,
        missed,
        candidates,
    }
}

struct TileResult {
    x0: usize,
    w: usize,
    h: usize,
    radiance: Vec<[f32; 3]>,
    coverage: Vec<f32>,
    depth: Vec<f32>,
    normal: Vec<[f32; 3]>,
    face_id: Vec<u32>,
    strip: Vec<Option<[f32; 3]>>,
    sample_tri: Vec<u32>,
    sample_depth: Vec<f32>,
    refined: usize,
    /// Pixels shaded at their smooth subset alone.
    smooth: usize,
}

/// Render the face pass.
pub fn render_faces(
    scene: &Scene,
    bvh: &Bvh,
    prepared: &[Prepared],
    sampling: Sampling,
    progress: &indicatif::ProgressBar,
) -> FaceBuffers {
    let cam = &scene.camera;
    let (width, height) = (cam.width, cam.height);
    let screen = screen_triangles(scene, true);
    let mut on_screen = vec![false; scene.triangles.len()];
    for st in &screen {
        on_screen[st.id as usize] = true;
    }
    // The face strips the fillets replace, for the composite (its faces
    // less the strips' light, `FaceBuffers::strip_radiance`).
    let strips = FaceStrips::build(scene, &on_screen);
    let sh = Shader {
        scene,
        bvh,
        prepared,
        strips: &strips,
    };
    let tiles_x = width.div_ceil(TILE);
    let tiles_y = height.div_ceil(TILE);
    // Bin in triangle order, so each tile's list is sorted.
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * tiles_y];
    for (i, st) in screen.iter().enumerate() {
        let (tx0, ty0) = (st.bbox[0] as usize / TILE, st.bbox[1] as usize / TILE);
        let (tx1, ty1) = (st.bbox[2] as usize / TILE, st.bbox[3] as usize / TILE);
        for ty in ty0..=ty1.min(tiles_y - 1) {
            for tx in tx0..=tx1.min(tiles_x - 1) {
                bins[ty * tiles_x + tx].push(i as u32);
            }
        }
    }
    progress.set_length((tiles_x * tiles_y) as u64);
    let n0 = sampling.base.max(1);
    let n1 = sampling.refine.max(n0);
    let projection = cam.projection;
    // One tile's pixels, from its own samples only.
    let render_tile = |t: usize| -> TileResult {
        let (tx, ty) = (t % tiles_x, t / tiles_x);
        let (x0, y0) = (tx * TILE, ty * TILE);
        let (w, h) = (TILE.min(width - x0), TILE.min(height - y0));
        let bin = &bins[t];
        let mut r = TileResult {
            x0,
            w,
            h,
            radiance: vec![[0.0; 3]; w * h],
            coverage: vec![0.0; w * h],
            depth: vec![f32::INFINITY; w * h],
            normal: vec![[0.0; 3]; w * h],
            face_id: vec![0; w * h],
            strip: vec![None; w * h],
            sample_tri: vec![u32::MAX; w * h * n0 * n0],
            sample_depth: vec![f32::INFINITY; w * h * n0 * n0],
            refined: 0,
            smooth: 0,
        };
        if bin.is_empty() {
            // No triangle reaches the tile: every pixel stays empty.
            progress.inc(1);
            return r;
        }
        let raster = raster_tile(&screen, bin, x0, y0, w, h, n0);
        // Every pixel's subset samples first (those of a pixel that is not
        // smooth are among the samples it shades anyway): a pixel is
        // smooth by its neighbours' as well as its own.
        let subset = smooth_subset(n0).filter(|_| sampling.smooth);
        let subset_of = |raster: &[(u32, f64)], px: usize, py: usize| -> Subset {
            let idx = subset?;
            let set = PixelSamples {
                raster,
                px,
                py,
                n: n0,
            };
            raster
                .iter()
                .any(|s| s.0 != u32::MAX)
                .then(|| idx.map(|k| shade_sample(sh, set, k, KnownLights::NONE)))
        };
        let mut subsets = TileSubsets {
            x0: x0 as isize - 1,
            y0: y0 as isize - 1,
            w: w + 2,
            slots: vec![None; (w + 2) * (h + 2)],
        };
        for local in 0..w * h {
            let (px, py) = (x0 + local % w, y0 + local / w);
            let k = subsets.slot(px as isize, py as isize);
            subsets.slots[k] = Some(subset_of(raster.pixel(local), px, py));
        }
        // A pixel around the tile: its subset samples alone rasterised,
        // from its own tile's triangles, as that tile does.
        let mut ring_raster = vec![(u32::MAX, f64::NEG_INFINITY); n0 * n0];
        let mut ring = |px: usize, py: usize| -> Subset {
            let idx = subset?;
            let own_bin = &bins[(py / TILE) * tiles_x + px / TILE];
            for k in idx {
                ring_raster[k] = raster_sample(&screen, own_bin, px, py, k, n0);
            }
            subset_of(&ring_raster, px, py)
        };
        for py in y0..y0 + h {
            for px in x0..x0 + w {
                let local = (py - y0) * w + (px - x0);
                let (base, missed) = (raster.pixel(local), raster.missed[local]);
                let bin = &raster.candidates[local];
                for (k, &(id, key)) in base.iter().enumerate() {
                    r.sample_tri[local * n0 * n0 + k] = id;
                    if id != u32::MAX {
                        r.sample_depth[local * n0 * n0 + k] = depth_of_key(projection, key) as f32;
                    }
                }
                // A pixel that one triangle, or one continuous surface,
                // covers whole with nothing showing in front is not mixed.
                let mixed = (missed || base.iter().any(|s| s.0 != base[0].0))
                    && !continuous_surface(scene, &screen, bin, base, px, py);
                if !mixed && base[0].0 == u32::MAX {
                    continue;
                }
                let own = subsets.slot(px as isize, py as isize);
                if !mixed && smooth(&mut subsets, (px, py), (width, height), &mut ring) {
                    if let Some(Some(four)) = &subsets.slots[own] {
                        // One triangle at every base sample and smooth
                        // shading: the subset's mean stands for them.
                        let (mut rgb, mut nsum) = ([0.0f64; 3], DVec3::ZERO);
                        for (s, _, _) in four.iter().flatten() {
                            for c in 0..3 {
                                rgb[c] += s.rgb[c];
                            }
                            nsum += s.normal;
                        }
                        let nearest = base
                            .iter()
                            .map(|&(_, key)| depth_of_key(projection, key))
                            .fold(f64::INFINITY, f64::min);
                        let nm = nsum.try_normalize().unwrap_or(DVec3::ZERO);
                        r.radiance[local] = rgb.map(|v| (v / 4.0) as f32);
                        r.coverage[local] = 1.0;
                        r.depth[local] = nearest as f32;
                        r.normal[local] = [nm.x as f32, nm.y as f32, nm.z as f32];
                        r.face_id[local] = most_seen_of(base) + 1;
                        r.smooth += 1;
                        continue;
                    }
                }
                let set = |raster, n| PixelSamples { raster, px, py, n };
                // The base samples, the subset's already shaded.
                let mut shaded: Vec<ShadedSample> = (0..n0 * n0)
                    .map(|k| {
                        let four = subsets.slots[own].as_ref().and_then(Option::as_ref);
                        let done = subset.zip(four).and_then(|(idx, four)| {
                            idx.iter().position(|&i| i == k).map(|i| four[i].clone())
                        });
                        done.unwrap_or_else(|| {
                            shade_sample(sh, set(base, n0), k, KnownLights::NONE)
                        })
                    })
                    .collect();
                let mut n = n0;
                // The strips' light comes from samples shaded at their own
                // positions: at a geometry edge the base ones, not the fine
                // samples that take their triangle's mean (set below).
                let mut strip_of_base = None;
                let agreed = KnownLights::agreed(&shaded);
                let shadow_mixed = shadow_boundary(&shaded);
                let steep_pixel = steep(&shaded);

                if (mixed || shadow_mixed || steep_pixel) && n1 > n0 {
                    // Exact coverage where it can be solved: each
                    // triangle's visible area of the pixel in closed
                    // form, times its mean shading over the samples
                    // that see it (the fine ones at a shadow boundary).
                    if let Some(parts) = exact_pixel(
                        sh,
                        &screen,
                        bin,
                        px,
                        py,
                        if shadow_mixed || steep_pixel {
                            None
                        } else {
                            Some(&shaded)
                        },
                        n1,
                        agreed,
                    ) {
                        r.refined += 1;
                        r.radiance[local] = parts.radiance;
                        r.coverage[local] = parts.coverage;
                        r.depth[local] = parts.depth;
                        r.normal[local] = parts.normal;
                        r.face_id[local] = parts.face_id;
                        r.strip[local] = parts.strip;
                        continue;
                    }
                }
                if shadow_mixed && n1 > n0 {
                    // A shadow boundary: shade every fine sample.
                    let fine = raster_pixel(&screen, bin, px, py, n1);
                    shaded = shade_fine(sh, set(&fine, n1), agreed);
                    n = n1;
                    r.refined += 1;
                } else if mixed && n1 > n0 {
                    // A geometry edge: fine coverage, each fine sample
                    // taking its triangle's mean shading over the base
                    // samples (or, for a triangle no base sample saw,
                    // its shading at its first fine sample).
                    let fine = raster_pixel(&screen, bin, px, py, n1);
                    strip_of_base = Some(StripLight::of_set(&strips, &shaded));
                    let mut by_triangle: Vec<(u32, Shaded, usize)> = Vec::new();
                    for (s, id, _) in shaded.iter().flatten() {
                        match by_triangle.iter_mut().find(|t| t.0 == *id) {
                            Some(t) => {
                                for c in 0..3 {
                                    t.1.rgb[c] += s.rgb[c];
                                }
                                t.1.normal += s.normal;
                                t.2 += 1;
                            }
                            None => by_triangle.push((*id, s.clone(), 1)),
                        }
                    }
                    for t in &mut by_triangle {
                        let k = t.2 as f64;
                        t.1.rgb = t.1.rgb.map(|v| v / k);
                        t.1.normal /= k;
                        t.2 = 1;
                    }
                    shaded = fine
                        .iter()
                        .enumerate()
                        .map(|(k, &(id, key))| {
                            (id != u32::MAX).then(|| {
                                let s = match by_triangle.iter().find(|t| t.0 == id) {
                                    Some(t) => t.1.clone(),
                                    None => {
                                        let (x, y) = sample_position(px, py, k, n1);
                                        let s = shade(sh, id, x, y);
                                        by_triangle.push((id, s.clone(), 1));
                                        s
                                    }
                                };
                                (s, id, key)
                            })
                        })
                        .collect();
                    n = n1;
                    r.refined += 1;
                }
                let count = (n * n) as f64;
                let mut sum = [0.0f64; 3];
                let mut nsum = DVec3::ZERO;
                let mut covered = 0usize;
                let mut nearest = f64::INFINITY;
                let mut ids: Vec<u32> = Vec::new();
                for (s, id, key) in shaded.iter().flatten() {
                    for c in 0..3 {
                        sum[c] += s.rgb[c];
                    }
                    nsum += s.normal;
                    covered += 1;
                    nearest = nearest.min(depth_of_key(projection, *key));
                    ids.push(*id);
                }
                if ids.is_empty() {
                    continue;
                }
                let best = most_seen(&mut ids);
                r.radiance[local] = sum.map(|v| (v / count) as f32);
                r.coverage[local] = (covered as f64 / count) as f32;
                r.depth[local] = nearest as f32;
                let nm = nsum.try_normalize().unwrap_or(DVec3::ZERO);
                r.normal[local] = [nm.x as f32, nm.y as f32, nm.z as f32];
                r.face_id[local] = best + 1;
                r.strip[local] = strip_of_base
                    .unwrap_or_else(|| StripLight::of_set(&strips, &shaded))
                    .mean();
            }
        }
        progress.inc(1);
        r
    };
    // Each row of tiles is one task, which renders its tiles in turn and
    // copies each into the frame as it finishes (every pixel belongs to
    // exactly one tile), so that no more than one tile per thread is held
    // apart from the frame; the samples of its pixels with geometry go to
    // the row's own list, the lists joined in row order at the end.
    let ns = n0 * n0;
    let rows = TILE * width;
    let mut out = FaceBuffers {
        width,
        height,
        base: n0,
        radiance: vec![[0.0; 3]; width * height],
        coverage: vec![0.0; width * height],
        depth: vec![0.0; width * height],
        normal: vec![[0.0; 3]; width * height],
        face_id: vec![0; width * height],
        strip_radiance: vec![None; width * height],
        samples_at: vec![u32::MAX; width * height],
        sample_tri: Vec::new(),
        sample_depth: Vec::new(),
        refined_pixels: 0,
        smooth_pixels: 0,
    };
    // Per row of tiles: its pixels that hold samples get their number
    // within the row (in the order its tiles finish), and the row's
    // samples come back in that order.
    let per_row: Vec<([usize; 2], Vec<u32>, Vec<f32>)> = out
        .radiance
        .par_chunks_mut(rows)
        .zip(out.coverage.par_chunks_mut(rows))
        .zip(out.depth.par_chunks_mut(rows))
        .zip(out.normal.par_chunks_mut(rows))
        .zip(out.face_id.par_chunks_mut(rows))
        .zip(out.strip_radiance.par_chunks_mut(rows))
        .zip(out.samples_at.par_chunks_mut(rows))
        .enumerate()
        .map(
            |(ty, ((((((radiance, coverage), depth), normal), face_id), strip), samples_at))| {
                let (mut refined, mut smooth) = (0, 0);
                let (mut tris, mut depths) = (Vec::new(), Vec::new());
                let mut held = 0u32;
                for tx in 0..tiles_x {
                    let t = &render_tile(ty * tiles_x + tx);
                    refined += t.refined;
                    smooth += t.smooth;
                    for y in 0..t.h {
                        for x in 0..t.w {
                            let l = y * t.w + x;
                            // Within this row of tiles.
                            let g = y * width + t.x0 + x;
                            radiance[g] = t.radiance[l];
                            coverage[g] = t.coverage[l];
                            depth[g] = t.depth[l];
                            normal[g] = t.normal[l];
                            face_id[g] = t.face_id[l];
                            strip[g] = t.strip[l];
                            // The samples, only where one sees a triangle.
                            let samples = &t.sample_tri[l * ns..(l + 1) * ns];
                            if samples.iter().any(|&id| id != u32::MAX) {
                                samples_at[g] = held;
                                held += 1;
                                tris.extend_from_slice(samples);
                                depths.extend_from_slice(&t.sample_depth[l * ns..(l + 1) * ns]);
                            }
                        }
                    }
                }
                ([refined, smooth], tris, depths)
            },
        )
        .collect();
    // Number the held pixels across the frame: each row's after the rows
    // above it.
    let mut first_of_row = Vec::with_capacity(per_row.len());
    let mut held = 0usize;
    for (_, tris, _) in &per_row {
        first_of_row.push(held as u32);
        held += tris.len() / ns;
    }
    out.samples_at
        .par_chunks_mut(rows)
        .zip(&first_of_row)
        .for_each(|(row, &first)| {
            for at in row.iter_mut().filter(|at| **at != u32::MAX) {
                *at += first;
            }
        });
    out.sample_tri = Vec::with_capacity(held * ns);
    out.sample_depth = Vec::with_capacity(held * ns);
    let (mut refined, mut smooth) = (0, 0);
    for ([r, s], tris, depths) in per_row {
        refined += r;
        smooth += s;
        out.sample_tri.extend_from_slice(&tris);
        out.sample_depth.extend_from_slice(&depths);
    }
    out.refined_pixels = refined;
    out.smooth_pixels = smooth;
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A fixture scene at width × height (its first camera, or the default
    /// view and rig), its BVH and its materials prepared for the Principled
    /// BSDF.
    fn fixture_scene(
        path: &std::path::Path,
        width: usize,
        height: usize,
    ) -> (Scene, Bvh, Vec<Prepared>) {
        scene_of(path, width, height, false)
    }

    /// [`fixture_scene`], its feature edges annotated in memory with the
    /// default settings when `annotated` (as `edgeflux render` does for a
    /// file without annotations).
    pub(crate) fn scene_of(
        path: &std::path::Path,
        width: usize,
        height: usize,
        annotated: bool,
    ) -> (Scene, Bvh, Vec<Prepared>) {
        let options = annotated.then(crate::AnnotateOptions::default);
        scene_annotated_with(path, width, height, options.as_ref())
    }

    /// The face pass of a test scene at the default sampling, without a
    /// progress bar.
    pub(crate) fn default_faces(scene: &Scene, bvh: &Bvh, prepared: &[Prepared]) -> FaceBuffers {
        render_faces(
            scene,
            bvh,
            prepared,
            Default::default(),
            &indicatif::ProgressBar::hidden(),
        )
    }

    /// [`fixture_scene`], its feature edges annotated in memory with
    /// `options` when given.
    pub(crate) fn scene_annotated_with(
        path: &std::path::Path,
        width: usize,
        height: usize,
        options: Option<&crate::AnnotateOptions>,
    ) -> (Scene, Bvh, Vec<Prepared>) {
        let loaded = crate::load::load(path, &Default::default()).expect("fixture loads");
        let stored = options.map(|options| {
            let annotation = crate::annotate(&loaded, options).expect("annotates");
            crate::render::annotation_to_stored(&annotation)
        });
        let scene = super::super::scene::build(
            &loaded,
            stored.as_deref(),
            &super::super::scene::CameraChoice::First,
            width,
            height,
        )
        .expect("scene builds");
        let bvh = Bvh::build(&scene.positions, &scene.triangles);
        let prepared = scene
            .materials
            .iter()
            .map(|m| m.prepare(crate::shade::principled::Model::Principled))
            .collect();
        (scene, bvh, prepared)
    }

    /// Five of the comparison scenes (not the angle sweep and the radius
    /// sweep's ends, added later) and the spur gear (default view and rig).
    fn fixture_files() -> Vec<std::path::PathBuf> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files: Vec<std::path::PathBuf> = [
            "cube_four_lights",
            "box_subpixel",
            "l_bracket_sun",
            "hex_prism",
            "spot_dielectric",
        ]
        .iter()
        .map(|n| root.join(format!("fixtures/comparison/{n}.glb")))
        .collect();
        files.push(root.join("fixtures/parts/spur_gear.glb"));
        files
    }

    /// The strips of a shader that tests without them.
    static NO_STRIPS: FaceStrips = FaceStrips::EMPTY;

    /// A fixture scene's shader, its screen triangles (back faces of closed
    /// solids left out, as the face pass does) and the list of them all,
    /// every pixel's candidates in the tests that raster pixel by pixel.
    fn shader_and_screen(
        (scene, bvh, prepared): &(Scene, Bvh, Vec<Prepared>),
    ) -> (Shader<'_>, Vec<ScreenTri>, Vec<u32>) {
        let screen = screen_triangles(scene, true);
        let all = (0..screen.len() as u32).collect();
        (
            Shader {
                scene,
                bvh,
                prepared,
                strips: &NO_STRIPS,
            },
            screen,
            all,
        )
    }

    /// [`fixture_files`], the other parts, and a generated assembly of
    /// gears and nuts written into a fresh temporary folder (returned, for
    /// the caller to remove).
    fn fixture_files_and_assembly(tag: &str) -> (Vec<std::path::PathBuf>, std::path::PathBuf) {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = fixture_files();
        for part in [
            "hex_nut.glb",
            "l_bracket.glb",
            "plate_with_holes.glb",
            "stepped_shaft.glb",
            "box.gltf",
        ] {
            files.push(root.join("fixtures/parts").join(part));
        }
        let dir = std::env::temp_dir().join(format!("edgeflux-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let assembly = dir.join("assembly.glb");
        let spec = crate::parts::SceneSpec::new("assembly", crate::parts::assembly(3000));
        crate::parts::write_scene(&spec, &assembly).expect("assembly written");
        files.push(assembly);
        (files, dir)
    }

    /// Leaving out the back faces of closed solids changes no sample: on
    /// the comparison scenes, every part and a generated assembly of gears
    /// and nuts (under their own or the default camera, and from inside
    /// the part and with the near plane cutting it, where nothing may be
    /// left out), every base (4 × 4) and fine (16 × 16) sample of every
    /// pixel sees the same triangle at the same depth key with and without
    /// them, to the bit. At least a third of all triangles must be left
    /// out somewhere, so that the test tests something.
    #[test]
    fn culled_back_faces_win_no_sample() {
        let (files, dir) = fixture_files_and_assembly("cull");
        let (mut culled, mut total) = (0usize, 0usize);
        for path in &files {
            let (mut scene, _, _) = fixture_scene(path, 96, 72);
            let mut views = vec![scene.camera.clone()];
            // From inside the solid, and with the near plane through it.
            let centre = scene
                .positions
                .iter()
                .fold(DVec3::ZERO, |s, p| s + p.as_dvec3())
                / scene.positions.len() as f64;
            let mut inside = scene.camera.clone();
            inside.eye = centre;
            views.push(inside);
            let mut cut = scene.camera.clone();
            cut.znear = (centre - cut.eye).dot(-cut.back);
            views.push(cut);
            for camera in views {
                scene.camera = camera;
                let (all, kept) = (
                    screen_triangles(&scene, false),
                    screen_triangles(&scene, true),
                );
                culled += all.len() - kept.len();
                total += all.len();
                for (px, py) in (0..72).flat_map(|y| (0..96).map(move |x| (x, y))) {
                    let near = |screen: &[ScreenTri]| -> Vec<u32> {
                        (0..screen.len() as u32)
                            .filter(|&t| {
                                let b = screen[t as usize].bbox;
                                b[0] <= px && px <= b[2] && b[1] <= py && py <= b[3]
                            })
                            .collect()
                    };
                    let (a, k) = (near(&all), near(&kept));
                    for n in [4, 16] {
                        let (px, py) = (px as usize, py as usize);
                        assert_eq!(
                            raster_pixel(&all, &a, px, py, n),
                            raster_pixel(&kept, &k, px, py, n),
                            "{} pixel ({px}, {py}) at {n} × {n}",
                            path.display()
                        );
                    }
                }
            }
        }
        std::fs::remove_dir_all(&dir).ok();
        eprintln!("{culled} of {total} screen triangles left out");
        assert!(3 * culled >= total, "only {culled} of {total} left out");
    }

    /// Smooth pixels, shaded at 2 × 2 of their base samples, against
    /// shading every base sample (`smooth: false`), on the comparison
    /// scenes and the spur gear under the default rig at 320 × 240: every
    /// other pixel is the same to the bit, and no pixel moves by more than
    /// the bound of `SMOOTH_SPREAD` (the samples' jitter across the
    /// steepest gradient a smooth pixel may have), nor the frame's total by
    /// more than 1e-4. At least a fifth of all the covered pixels must be
    /// smooth, so the path is exercised (the spot scene has few: its cone
    /// and highlight fill most of what it lights).
    #[test]
    fn smooth_pixels_match_shading_every_sample() {
        let files = fixture_files();
        // 2 · (1/8 px)√2 · (SMOOTH_SPREAD / 3 px).
        let bound = 2.0 * 0.125 * 2f64.sqrt() * SMOOTH_SPREAD / 3.0;
        let (mut all_covered, mut all_smooth) = (0, 0);
        for path in files {
            let (scene, bvh, prepared) = fixture_scene(&path, 320, 240);
            let hidden = indicatif::ProgressBar::hidden();
            let render = |smooth| {
                let sampling = Sampling {
                    smooth,
                    ..Sampling::default()
                };
                render_faces(&scene, &bvh, &prepared, sampling, &hidden)
            };
            let (fast, full) = (render(true), render(false));
            assert_eq!(full.smooth_pixels, 0);
            let lum = |p: &[f32; 3]| p.iter().map(|&v| v as f64).sum::<f64>();
            let (mut changed, mut worst, mut total_fast, mut total_full) = (0, 0.0f64, 0.0, 0.0);
            for (a, b) in fast.radiance.iter().zip(&full.radiance) {
                total_fast += lum(a);
                total_full += lum(b);
                if a != b {
                    changed += 1;
                    worst = worst.max((lum(a) - lum(b)).abs() / lum(b).max(1e-12));
                }
            }
            let covered = full.coverage.iter().filter(|&&c| c > 0.0).count();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            eprintln!(
                "{name}: {} of {covered} covered pixels smooth, {changed} changed, worst {worst:.2e}, total {:.2e}",
                fast.smooth_pixels,
                (total_fast - total_full) / total_full
            );
            all_covered += covered;
            all_smooth += fast.smooth_pixels;
            assert!(
                changed <= fast.smooth_pixels,
                "{name}: other pixels changed"
            );
            assert!(
                worst <= bound,
                "{name}: a smooth pixel moved by {worst:.2e}"
            );
            assert!(
                ((total_fast - total_full) / total_full).abs() <= 1e-4,
                "{name}: total moved"
            );
            assert_eq!(fast.coverage, full.coverage, "{name}: coverage");
            assert_eq!(fast.depth, full.depth, "{name}: depth");
            assert_eq!(fast.face_id, full.face_id, "{name}: face ids");
        }
        assert!(
            all_smooth * 5 >= all_covered,
            "{all_smooth} of {all_covered} smooth"
        );
    }

    /// A pixel taken as one continuous surface needs no exact coverage.
    /// Wherever `continuous_surface` holds for a pixel that several
    /// triangles cross (or that a triangle no sample sees overlaps), and
    /// its base samples show no shadow boundary and no steep shading (as
    /// the face pass asks), the mean of its base samples and exact coverage
    /// (each triangle's area times its samples' mean) are both held to the
    /// pixel's 16 × 16 samples shaded in full: the base mean may be at most
    /// 0.5% of the pixel further off than exact coverage (worst seen 0.30%,
    /// a spot light's falloff across a quad's diagonal), and no further off
    /// in the sum of squares (×1.1; they are equal here, 5.05e-3 and
    /// 5.06e-3 RMS). With
    /// either guard of `continuous_surface` removed the test fails: without
    /// the depth test a face showing between samples puts a pixel 75%
    /// off, without the shared edges a hole 122%. Scenes: the comparison
    /// scenes and the spur gear at 320 × 240; at least 200 pixels must be
    /// tested (about 6,700 are; 94,000 were while the back faces of closed
    /// solids were rasterised, a hidden back face making a pixel mixed).
    #[test]
    fn continuous_pixels_match_exact_coverage() {
        let files = fixture_files();
        let (mut tested, mut worst) = (0usize, 0.0f64);
        let (mut sum_c, mut sum_e, mut worst_e) = (0.0f64, 0.0f64, 0.0f64);
        for path in files {
            let fixture = fixture_scene(&path, 320, 240);
            let (sh, screen, all) = shader_and_screen(&fixture);
            let scene = &fixture.0;
            let n = 4;
            for py in 0..scene.camera.height {
                for px in 0..scene.camera.width {
                    let candidates: Vec<u32> = all
                        .iter()
                        .copied()
                        .filter(|&t| screen[t as usize].overlaps_pixel(px as f64, py as f64))
                        .collect();
                    let base = raster_pixel(&screen, &candidates, px, py, n);
                    let several = base.iter().any(|s| s.0 != base[0].0)
                        || candidates
                            .iter()
                            .any(|&t| !base.iter().any(|s| s.0 == screen[t as usize].id));
                    if !several || !continuous_surface(scene, &screen, &candidates, &base, px, py) {
                        continue;
                    }
                    let set = PixelSamples {
                        raster: &base,
                        px,
                        py,
                        n,
                    };
                    let shaded = shade_samples(sh, set, KnownLights::NONE);
                    if shadow_boundary(&shaded) || steep(&shaded) {
                        continue;
                    }
                    let lum = |rgb: [f64; 3]| rgb[0] + rgb[1] + rgb[2];
                    let mean = shaded
                        .iter()
                        .flatten()
                        .map(|(s, _, _)| lum(s.rgb))
                        .sum::<f64>()
                        / (n * n) as f64;
                    let exact = exact_pixel(
                        sh,
                        &screen,
                        &candidates,
                        px,
                        py,
                        Some(&shaded),
                        16,
                        KnownLights::NONE,
                    );
                    let Some(exact) = exact else {
                        continue; // too many triangles to solve exactly
                    };
                    let exact = exact.radiance.iter().map(|&v| v as f64).sum::<f64>();
                    // The pixel's box-filtered shading, from 16 × 16 samples.
                    let fine = raster_pixel(&screen, &candidates, px, py, 16);
                    let set16 = PixelSamples {
                        raster: &fine,
                        px,
                        py,
                        n: 16,
                    };
                    let reference = shade_samples(sh, set16, KnownLights::NONE)
                        .iter()
                        .flatten()
                        .map(|(s, _, _)| lum(s.rgb))
                        .sum::<f64>()
                        / 256.0;
                    let err = (mean - reference).abs() / reference.abs().max(1e-12);
                    let err_exact = (exact - reference).abs() / reference.abs().max(1e-12);
                    sum_c += err * err;
                    sum_e += err_exact * err_exact;
                    worst_e = worst_e.max(err_exact);
                    worst = worst.max(err - err_exact);
                    tested += 1;
                }
            }
        }
        eprintln!("{tested} continuous pixels, worst {worst:.2e} rms {:.2e}; exact coverage: worst {worst_e:.2e} rms {:.2e}", (sum_c / tested as f64).sqrt(), (sum_e / tested as f64).sqrt());
        assert!(tested >= 200, "only {tested} continuous pixels");
        assert!(
            worst <= 5e-3,
            "a continuous pixel is {worst:.2e} further off than exact coverage"
        );
        assert!(
            sum_c <= 1.1 * sum_e,
            "continuous pixels are further off than exact coverage"
        );
    }

    /// `shade_fine` spares shadow rays only where neighbours agree: on the
    /// comparison scenes, the parts and a generated assembly at 160 × 120
    /// (a sun's straight shadow edges on the L-bracket, point lights' on
    /// the others, gears shadowing their neighbours), at every pixel the
    /// base samples flag as a shadow boundary, it must find the same lit
    /// lights as shading every fine sample in full at all but a few
    /// samples (a boundary that only clips a block's corner between first
    /// samples), and the same pixel mean to within those. (It misses 8 of
    /// 213,120 here, with or without one_plane's inference across the
    /// triangles of a flat face; first samples only at the blocks'
    /// top-left corners missed 35 of the L-bracket's 13,663 alone, next to
    /// the pixels' bottom side.)
    #[test]
    fn fine_shading_spares_rays_not_shadows() {
        let (files, dir) = fixture_files_and_assembly("fine");
        let (n0, n1) = (4, 16);
        let (mut pixels, mut samples, mut differing) = (0, 0, 0);
        let mut worst = 0.0f64;
        for path in &files {
            let fixture = fixture_scene(path, 160, 120);
            let (sh, screen, all) = shader_and_screen(&fixture);
            let scene = &fixture.0;
            for py in 0..scene.camera.height {
                for px in 0..scene.camera.width {
                    let base = raster_pixel(&screen, &all, px, py, n0);
                    let set = |raster, n| PixelSamples { raster, px, py, n };
                    let shaded = shade_samples(sh, set(&base, n0), KnownLights::NONE);
                    if !shadow_boundary(&shaded) {
                        continue;
                    }
                    let known = KnownLights::agreed(&shaded);
                    let fine = raster_pixel(&screen, &all, px, py, n1);
                    let full = shade_samples(sh, set(&fine, n1), known);
                    let spared = shade_fine(sh, set(&fine, n1), known);
                    let mean = |s: &[ShadedSample]| {
                        s.iter()
                            .flatten()
                            .map(|(x, _, _)| x.rgb.iter().sum::<f64>())
                            .sum::<f64>()
                            / (n1 * n1) as f64
                    };
                    for (a, b) in full.iter().zip(&spared) {
                        if let (Some(a), Some(b)) = (a, b) {
                            samples += 1;
                            differing += usize::from(a.0.lit != b.0.lit);
                        }
                    }
                    let (m_full, m_spared) = (mean(&full), mean(&spared));
                    // Against the brightest sample: a wrong sample moves the
                    // mean by at most that over n1².
                    let brightest = full
                        .iter()
                        .flatten()
                        .map(|(x, _, _)| x.rgb.iter().sum::<f64>())
                        .fold(0.0, f64::max);
                    worst = worst.max((m_spared - m_full).abs() / brightest.max(1e-12));
                    pixels += 1;
                }
            }
        }
        std::fs::remove_dir_all(&dir).ok();
        assert!(pixels > 20, "only {pixels} shadow-boundary pixels");
        // Tolerances: at most 0.1% of the samples, and no pixel's mean off
        // by more than two of its 256 samples at its brightest.
        assert!(
            differing * 1000 <= samples,
            "{differing} of {samples} samples differ"
        );
        assert!(worst <= 2.0 / 256.0, "a pixel mean is off by {worst}");
        eprintln!("{pixels} pixels, {differing} of {samples} samples differ, worst {worst:.2e}");
    }
}
