//! Exact box-filter splatting of a band: the screen region swept by a line
//! whose ends move linearly from one segment (`lo`) to another (`hi`),
//! carrying a density p(u) across it (u ∈ [0, 1] from lo to hi) that is
//! even along it. A slice of a fillet is such a band, the density being
//! where across the slice its highlight sits; so is a strip of face.
//! The density is made of a few equal cells across the band, each with
//! its own share and mean.
//!
//! For every pixel the splat needs, for each of two densities p,
//!   weighted = ∫₀¹ p(u) ℓ(u) du,
//! ℓ(u) the length of the line at u inside the pixel (so that a quantity
//! per unit line length times this is what the band puts in the pixel;
//! for the even density p = 1 it is the mean length there).
//! Between breakpoints, where an end of the line crosses a pixel line or
//! the line passes a pixel corner, every line crosses the same pixels, and
//! each length is affine in u (exactly so when lo and hi are parallel; a
//! fillet slice's bound lines meet only at the edge's vanishing point).
//! So over an interval [u₀, u₁] with lengths ℓ₀, ℓ₁ at its ends
//!   weighted = ℓ₀ (ΔP − G) + ℓ₁ G,  G = (ΔP₁ − u₀ ΔP) / (u₁ − u₀)
//! (for p = 1, (ℓ₀ + ℓ₁)(u₁ − u₀) / 2), with P(u) = ∫₀ᵘ p and
//! P₁(u) = ∫₀ᵘ x p(x) dx in closed form ([`Density::cumulative`]). Unlike lines drawn across the band, this has
//! no spacing to resolve: a band of any width is split over pixels as its
//! area is.

use super::splat::clip_to_pixels;

/// Most cells of a [`Density`].
pub const MOST_CELLS: usize = 4;

/// A density across a band, p ≥ 0 on [0, 1] with ∫ p = 1, made of n equal
/// cells, each holding a given share of the whole with a given mean
/// within it (in fractions of the cell). Within a cell the shape is
/// `cell_shape`'s for that mean.
#[derive(Clone, Copy, Debug)]
pub struct Density {
    mass: [f64; MOST_CELLS],
    mean: [f64; MOST_CELLS],
    n: usize,
}

/// The shape within a cell with mean `c` (a fraction of the cell), as
/// (∫₀ʸ q, ∫₀ʸ x q(x) dx) for the density q on [0, 1]: linear,
/// q = 1 + 12(c − ½)(x − ½), for 1/3 ≤ c ≤ 2/3; q ∝ x^m with mean
/// (m + 1)/(m + 2) = c above, mirrored below. Both are non-negative, and
/// they meet at c = 2/3 (q = 2x); c = ½ is even.
fn cell_shape(c: f64, y: f64) -> (f64, f64) {
    let y = y.clamp(0.0, 1.0);
    if c < 0.5 {
        // q(x) = r(1 − x), r the shape with mean 1 − c:
        // Q(y) = 1 − R(1 − y), Q₁(y) = Q(y) − (R₁(1) − R₁(1 − y)).
        let (r, r1) = cell_shape(1.0 - c, 1.0 - y);
        let q = 1.0 - r;
        return (q, q - (1.0 - c - r1));
    }
    if c <= 2.0 / 3.0 {
        let b = 12.0 * (c - 0.5);
        let y2 = y * y;
        (
            y + 0.5 * b * (y2 - y),
            0.5 * y2 + b * (y2 * y / 3.0 - 0.25 * y2),
        )
    } else {
        let m = (2.0 * c - 1.0) / (1.0 - c).max(1e-12);
        let q = y.powf(m + 1.0);
        (q, (m + 1.0) / (m + 2.0) * q * y)
    }
}

impl Density {
    /// The density whose cells hold shares of the whole in proportion to
    /// `weights`, cell j's mean within it being `moments[j] / weights[j]`
    /// (so `moments` are the weights times the means). It is even if the
    /// weights are all zero or not finite; a negative weight (from
    /// rounding) counts as zero, and a mean is clamped to [0, 1].
    pub fn cells(weights: &[f64], moments: &[f64]) -> Density {
        let n = weights.len().clamp(1, MOST_CELLS);
        let (mut mass, mut mean) = ([0.0; MOST_CELLS], [0.5; MOST_CELLS]);
        for j in 0..n.min(weights.len()) {
            let w = weights[j];
            if w.is_finite() && w > 0.0 {
                mass[j] = w;
                let c = moments.get(j).map_or(0.5, |m| m / w);
                mean[j] = if c.is_finite() {
                    c.clamp(0.0, 1.0)
                } else {
                    0.5
                };
            }
        }
        let total: f64 = mass.iter().sum();
        if total > 0.0 {
            mass.iter_mut().for_each(|m| *m /= total);
            Density { mass, mean, n }
        } else {
            Density::even()
        }
    }

    /// The even density.
    pub fn even() -> Density {
        let mut mass = [0.0; MOST_CELLS];
        mass[0] = 1.0;
        Density {
            mass,
            mean: [0.5; MOST_CELLS],
            n: 1,
        }
    }

    /// Its mean, ∫ x p(x) dx.
    pub fn mean(&self) -> f64 {
        let n = self.n as f64;
        (0..self.n)
            .map(|j| self.mass[j] * (j as f64 + self.mean[j]) / n)
            .sum()
    }

    /// (P(u), P₁(u)) = (∫₀ᵘ p, ∫₀ᵘ x p(x) dx): the whole cells below u, and
    /// of cell j (from j/n) at y = n u − j within it, m_j Q(y) and
    /// m_j (j Q(y) + Q₁(y)) / n, (Q, Q₁) its `cell_shape`.
    pub fn cumulative(&self, u: f64) -> (f64, f64) {
        let u = u.clamp(0.0, 1.0);
        let n = self.n as f64;
        let j = ((u * n) as usize).min(self.n - 1);
        let (mut p, mut p1) = (0.0, 0.0);
        for i in 0..j {
            p += self.mass[i];
            p1 += self.mass[i] * (i as f64 + self.mean[i]) / n;
        }
        if self.mass[j] > 0.0 {
            let (q, q1) = cell_shape(self.mean[j], u * n - j as f64);
            p += self.mass[j] * q;
            p1 += self.mass[j] * (j as f64 * q + q1) / n;
        }
        (p, p1)
    }
}

/// A segment on screen, from its first end to its second.
pub type Line = ([f64; 2], [f64; 2]);

/// Buffers a band splat reuses (empty until first needed).
#[derive(Default)]
pub struct BandScratch {
    cuts: Vec<f64>,
    here: Vec<(u32, f64)>,
    next: Vec<(u32, f64)>,
}

/// Most breakpoints a band is cut at exactly (a fillet slice's band,
/// 0.2 px by half a pixel, has a few). A band that would need more, one
/// whose ends project far off just in front of the near plane, is cut
/// into [`FALLBACK_CUTS`] even intervals instead, each taken as affine:
/// its totals are kept, but not its split over pixels (0.12 of a
/// pixel's length off at worst in `band_splat_beyond_most_cuts_keeps_totals`).
const MOST_CUTS: usize = 4096;
const FALLBACK_CUTS: usize = 64;

fn lerp(a: [f64; 2], b: [f64; 2], u: f64) -> [f64; 2] {
    [a[0] + (b[0] - a[0]) * u, a[1] + (b[1] - a[1]) * u]
}

fn length(l: &Line) -> f64 {
    let d = [l.1[0] - l.0[0], l.1[1] - l.0[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// The pixel lines k (integers, 0 ≤ k ≤ size) strictly between a and b.
fn lines_between(a: f64, b: f64, size: usize) -> std::ops::Range<i64> {
    let (lo, hi) = (a.min(b), a.max(b));
    let first = (lo.floor() + 1.0).max(0.0);
    let last = (hi.ceil() - 1.0).min(size as f64);
    // Empty when first > last (saturating casts keep far values in range).
    first as i64..last as i64 + 1
}

/// Whether the band from `lo` to `hi` lies inside one pixel (its four
/// corners do: it is their convex hull).
pub fn within_one_pixel(lo: &Line, hi: &Line) -> bool {
    let cell = |p: &[f64; 2]| (p[0].floor(), p[1].floor());
    let first = cell(&lo.0);
    [lo.1, hi.0, hi.1].iter().all(|p| cell(p) == first)
}

/// Splat the band from `lo` to `hi` with two densities across it:
/// `emit(pixel, weighted)` for every pixel it covers, `weighted[k]` for
/// `densities[k]` as the module comment defines it (a pixel may be
/// emitted more than once; the sums are what count). Pixels off the
/// `width` × `height` frame get nothing.
pub fn splat_band(
    lo: Line,
    hi: Line,
    densities: &[Density; 2],
    (width, height): (usize, usize),
    scratch: &mut BandScratch,
    mut emit: impl FnMut(u32, [f64; 2]),
) {
    let corners = [lo.0, lo.1, hi.0, hi.1];
    if corners.iter().flatten().any(|v| !v.is_finite()) {
        return;
    }
    let one_pixel = within_one_pixel(&lo, &hi);
    let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &corners {
        for a in 0..2 {
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
    }
    // The whole band inside one pixel (it is the convex hull of its
    // corners): ℓ(u) = |line(u)|, affine in u, so weighted = ℓ₀(1 − c) + ℓ₁c
    // for a density of mean c.
    if one_pixel {
        let (x, y) = (min[0].floor(), min[1].floor());
        if x >= 0.0 && y >= 0.0 && x < width as f64 && y < height as f64 {
            let (l0, l1) = (length(&lo), length(&hi));
            emit(
                (y as usize * width + x as usize) as u32,
                densities.map(|d| l0 * (1.0 - d.mean()) + l1 * d.mean()),
            );
        }
        return;
    }
    let BandScratch { cuts, here, next } = scratch;
    cuts.clear();
    cuts.extend([0.0, 1.0]);
    let size = [width, height];
    // Where either end of the line crosses a pixel line.
    for (from, to) in [(lo.0, hi.0), (lo.1, hi.1)] {
        for a in 0..2 {
            let d = to[a] - from[a];
            for k in lines_between(from[a], to[a], size[a]) {
                cuts.push((k as f64 - from[a]) / d);
            }
        }
    }
    // Where the line passes a pixel corner P: cross(D(u), P − A(u)) = 0
    // with A(u) = A₀ + u ΔA and D(u) = D₀ + u ΔD, its ends and direction;
    // its u² term, cross(ΔD, ΔA), vanishes for parallel lo and hi and is
    // dropped.
    let (xs, ys) = (
        lines_between(min[0], max[0], width),
        lines_between(min[1], max[1], height),
    );
    let grid = xs.clone().count() * ys.clone().count();
    if cuts.len() + grid > MOST_CUTS {
        cuts.clear();
        cuts.extend((0..=FALLBACK_CUTS).map(|k| k as f64 / FALLBACK_CUTS as f64));
    } else {
        let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
        let d0 = [lo.1[0] - lo.0[0], lo.1[1] - lo.0[1]];
        let dd = [hi.1[0] - hi.0[0] - d0[0], hi.1[1] - hi.0[1] - d0[1]];
        let da = [hi.0[0] - lo.0[0], hi.0[1] - lo.0[1]];
        for x in xs {
            for y in ys.clone() {
                let r = [x as f64 - lo.0[0], y as f64 - lo.0[1]];
                let slope = cross(dd, r) - cross(d0, da);
                if slope != 0.0 {
                    cuts.push(-cross(d0, r) / slope);
                }
            }
        }
    }
    cuts.retain(|u| (0.0..=1.0).contains(u));
    cuts.sort_unstable_by(f64::total_cmp);
    let clip = |u: f64, out: &mut Vec<(u32, f64)>| {
        out.clear();
        let (a, b) = (lerp(lo.0, hi.0, u), lerp(lo.1, hi.1, u));
        clip_to_pixels(a, b, width, height, out);
        // A piece of rounding's length between two crossings at one point
        // (the line through a pixel corner) can fall in the pixel beside
        // it: one length per pixel, so the two ends pair up.
        out.dedup_by(|next, kept| {
            let same = next.0 == kept.0;
            if same {
                kept.1 += next.1;
            }
            same
        });
    };
    let mut u0 = cuts[0];
    let mut at0 = densities.map(|d| d.cumulative(u0));
    clip(u0, here);
    for &u1 in &cuts[1..] {
        if u1 - u0 <= 1e-12 {
            continue;
        }
        clip(u1, next);
        let at1 = densities.map(|d| d.cumulative(u1));
        // Per density, the weights of the lengths at u₀ and at u₁.
        let w: [(f64, f64); 2] = std::array::from_fn(|k| {
            let dp = at1[k].0 - at0[k].0;
            let g = ((at1[k].1 - at0[k].1) - u0 * dp) / (u1 - u0);
            (dp - g, g)
        });
        let weighted = |l0: f64, l1: f64| w.map(|(w0, w1)| l0 * w0 + l1 * w1);
        for &(pixel, l0) in here.iter() {
            let l1 = next.iter().find(|p| p.0 == pixel).map_or(0.0, |p| p.1);
            emit(pixel, weighted(l0, l1));
        }
        for &(pixel, l1) in next.iter() {
            if !here.iter().any(|p| p.0 == pixel) {
                emit(pixel, weighted(0.0, l1));
            }
        }
        std::mem::swap(here, next);
        (u0, at0) = (u1, at1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::XorShift;

    /// Each density is non-negative, has ∫ p = 1 and its cells' shares
    /// and means, its first moment's cumulative is that of its density
    /// (on each of 4000 fine cells, ∫ x p between its ends × ∫ p), and
    /// with no weight, or
    /// equal cells of mean ½, it is even.
    #[test]
    fn densities_keep_flux_and_shares() {
        let mut rng = XorShift::new(0xCE11_5EED_0000_0042);
        for case in 0..200 {
            let n = 1 + case % MOST_CELLS;
            let weights: Vec<f64> = (0..n).map(|_| rng.unit() * rng.unit()).collect();
            let means: Vec<f64> = (0..n).map(|_| rng.unit()).collect();
            let moments: Vec<f64> = weights.iter().zip(&means).map(|(w, c)| w * c).collect();
            let total: f64 = weights.iter().sum();
            let d = Density::cells(&weights, &moments);
            let (p1, m1) = d.cumulative(1.0);
            assert!((p1 - 1.0).abs() < 1e-12, "{weights:?}: ∫ p = {p1}");
            assert!((m1 - d.mean()).abs() < 1e-12, "{weights:?}: mean {m1}");
            for (i, w) in weights.iter().enumerate() {
                let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                let (lo, hi) = (d.cumulative(a), d.cumulative(b));
                let share = hi.0 - lo.0;
                assert!((share - w / total).abs() < 1e-12, "{weights:?}: cell {i}");
                // The cell's mean, in fractions of the cell.
                let mean = ((hi.1 - lo.1) / share - a) * n as f64;
                assert!(
                    (mean - means[i]).abs() < 1e-9,
                    "{means:?}: cell {i} mean {mean}"
                );
            }
            let fine = 4000;
            let mut prev = (0.0, 0.0);
            for k in 1..=fine {
                let x = k as f64 / fine as f64;
                let now = d.cumulative(x);
                assert!(now.0 >= prev.0 - 1e-15, "{weights:?}: P falls at {x}");
                // ∫ x p over [x − h, x] lies between (x − h) ΔP and x ΔP.
                let (dp, dp1, h) = (now.0 - prev.0, now.1 - prev.1, 1.0 / fine as f64);
                assert!(
                    dp1 >= (x - h) * dp - 1e-15 && dp1 <= x * dp + 1e-15,
                    "{weights:?} {means:?} at {x}: {dp1} for {dp}"
                );
                prev = now;
            }
        }
        for d in [
            Density::even(),
            Density::cells(&[0.0; 3], &[0.0; 3]),
            Density::cells(&[f64::NAN], &[0.3]),
            Density::cells(&[1.0, 1.0], &[0.5, 0.5]),
        ] {
            for k in 0..=10 {
                let u = k as f64 / 10.0;
                let (p, p1) = d.cumulative(u);
                assert!((p - u).abs() < 1e-15 && (p1 - 0.5 * u * u).abs() < 1e-15);
            }
        }
    }

    /// The band splat against many lines drawn across the band (the
    /// midpoint rule in u, each line split by exact length): for random
    /// parallelogram bands from 0.01 to 3 px wide and long, at any angle,
    /// some reaching off the frame, with densities of one to four cells, every
    /// pixel's weighted and even sums agree to 2e-6 of the band's length
    /// (measured 6.7e-7: the midpoint rule's own error over 20,000 lines),
    /// and for bands inside the frame the sums over pixels are the band's
    /// totals: its mean length, also when weighted by the density.
    #[test]
    fn band_splat_matches_dense_lines() {
        let mut rng = XorShift::new(0xBA2D_5EED_0001_2345);
        let frame = (20usize, 20usize);
        let mut worst = 0.0f64;
        for case in 0..400 {
            let centre = [1.0 + 18.0 * rng.unit(), 1.0 + 18.0 * rng.unit()];
            let angle = std::f64::consts::TAU * rng.unit();
            let along = 0.01 + 3.0 * rng.unit();
            let across = 0.01 + 3.0 * rng.unit();
            let skew = rng.unit() - 0.5;
            let dir = [angle.cos(), angle.sin()];
            let side = [-dir[1] + skew * dir[0], dir[0] + skew * dir[1]];
            let at = |s: f64, a: f64| {
                [
                    centre[0] + dir[0] * s + side[0] * a,
                    centre[1] + dir[1] * s + side[1] * a,
                ]
            };
            let lo = (
                at(-along / 2.0, -across / 2.0),
                at(along / 2.0, -across / 2.0),
            );
            let hi = (
                at(-along / 2.0, across / 2.0),
                at(along / 2.0, across / 2.0),
            );
            let cells = 1 + case % MOST_CELLS;
            let weights: Vec<f64> = (0..cells).map(|_| rng.unit()).collect();
            let moments: Vec<f64> = weights.iter().map(|w| w * rng.unit()).collect();
            let density = Density::cells(&weights, &moments);
            let densities = [density, Density::even()];
            let pixels = frame.0 * frame.1;
            let (mut weighted, mut even) = (vec![0.0; pixels], vec![0.0; pixels]);
            let mut scratch = BandScratch::default();
            splat_band(lo, hi, &densities, frame, &mut scratch, |p, [w, e]| {
                weighted[p as usize] += w;
                even[p as usize] += e;
            });
            let n = 20_000;
            let (mut ref_w, mut ref_e) = (vec![0.0; pixels], vec![0.0; pixels]);
            let mut pieces = Vec::new();
            for k in 0..n {
                let (u0, u1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
                let share = density.cumulative(u1).0 - density.cumulative(u0).0;
                let u = 0.5 * (u0 + u1);
                pieces.clear();
                clip_to_pixels(
                    lerp(lo.0, hi.0, u),
                    lerp(lo.1, hi.1, u),
                    frame.0,
                    frame.1,
                    &mut pieces,
                );
                for &(p, l) in &pieces {
                    ref_w[p as usize] += share * l;
                    ref_e[p as usize] += l / n as f64;
                }
            }
            for p in 0..pixels {
                for (ours, theirs) in [(weighted[p], ref_w[p]), (even[p], ref_e[p])] {
                    let off = (ours - theirs).abs() / along;
                    worst = worst.max(off);
                    assert!(off < 2e-6, "case {case} pixel {p}: {ours} vs {theirs}; lo {lo:?} hi {hi:?} c {} w {} {} e {} {}", density.mean(), weighted[p], ref_w[p], even[p], ref_e[p]);
                }
            }
            let inside = [lo.0, lo.1, hi.0, hi.1]
                .iter()
                .all(|p| p[0] >= 0.0 && p[1] >= 0.0 && p[0] <= 20.0 && p[1] <= 20.0);
            if !inside {
                continue;
            }
            let total: f64 = even.iter().sum();
            let total_w: f64 = weighted.iter().sum();
            assert!(
                (total - along).abs() < 1e-9 * along,
                "case {case}: {total} vs {along}"
            );
            assert!(
                (total_w - along).abs() < 1e-9 * along,
                "case {case}: {total_w}"
            );
        }
        eprintln!("band splat against 20,000 lines: worst {worst:.2e} of the band's length");
    }

    /// Long bands against 20,000 lines: one 40 px long, 2.4 px wide, at a
    /// slant, cut exactly at its 130 or so breakpoints, agrees in every
    /// pixel to 2e-6 of the band's length; one 400 px long, beyond
    /// MOST_CUTS, keeps its totals, and its split over pixels (even
    /// intervals, each taken as affine) is printed, not bounded.
    #[test]
    fn band_splat_beyond_most_cuts_keeps_totals() {
        let frame = (420usize, 50usize);
        let (weights, moments) = ([0.3, 0.7], [0.3 * 0.2, 0.7 * 0.9]);
        let densities = [Density::cells(&weights, &moments), Density::even()];
        let bands = [
            (([5.3, 8.2], [45.7, 9.9]), ([5.1, 10.6], [45.5, 12.3]), true),
            (
                ([5.3, 8.2], [405.7, 19.9]),
                ([5.1, 30.6], [405.5, 42.3]),
                false,
            ),
        ];
        for (lo, hi, exact) in bands {
            let pixels = frame.0 * frame.1;
            let mut sums = vec![[0.0; 2]; pixels];
            let mut scratch = BandScratch::default();
            splat_band(lo, hi, &densities, frame, &mut scratch, |p, w| {
                sums[p as usize][0] += w[0];
                sums[p as usize][1] += w[1];
            });
            let length = 0.5 * (super::length(&lo) + super::length(&hi));
            for k in 0..2 {
                let total: f64 = sums.iter().map(|s| s[k]).sum();
                assert!(
                    (total - length).abs() < 1e-9 * length,
                    "density {k}: {total} vs {length}"
                );
            }
            let n = 20_000;
            let mut reference = vec![[0.0; 2]; pixels];
            let mut pieces = Vec::new();
            for j in 0..n {
                let (u0, u1) = (j as f64 / n as f64, (j + 1) as f64 / n as f64);
                let shares = densities.map(|d| d.cumulative(u1).0 - d.cumulative(u0).0);
                let u = 0.5 * (u0 + u1);
                pieces.clear();
                let (a, b) = (lerp(lo.0, hi.0, u), lerp(lo.1, hi.1, u));
                clip_to_pixels(a, b, frame.0, frame.1, &mut pieces);
                for &(p, l) in &pieces {
                    for k in 0..2 {
                        reference[p as usize][k] += shares[k] * l;
                    }
                }
            }
            let worst = (0..pixels)
                .flat_map(|p| (0..2).map(move |k| (p, k)))
                .map(|(p, k)| (sums[p][k] - reference[p][k]).abs())
                .fold(0.0f64, f64::max);
            eprintln!("band {length:.0} px long: worst pixel {worst:.2e} off");
            if exact {
                assert!(worst < 2e-6 * length, "worst pixel {worst}");
            }
        }
    }
}
