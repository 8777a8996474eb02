//! Exact box-filter splatting of a band: the screen region swept by a line
//! whose ends move linearly from one segment (`lo`) to another (`hi`),
//! carrying a density p(u) across it (u ∈ [0, 1] from lo to hi) that is
//! even along it. A slice of a fillet is such a band, the density being
//! where across the slice its highlight sits; so is a strip of face.
//!
//! For every pixel the splat needs
//!   weighted = ∫₀¹ p(u) ℓ(u) du  and  even = ∫₀¹ ℓ(u) du,
//! ℓ(u) the length of the line at u inside the pixel (so that a quantity
//! per unit line length times these is what the band puts in the pixel).
//! Between breakpoints, where an end of the line crosses a pixel line or
//! the line passes a pixel corner, every line crosses the same pixels, and
//! each length is affine in u (exactly so when lo and hi are parallel; a
//! fillet slice's bound lines meet only at the edge's vanishing point).
//! So over an interval [u₀, u₁] with lengths ℓ₀, ℓ₁ at its ends
//!   weighted = ℓ₀ (ΔP − G) + ℓ₁ G,  G = (ΔP₁ − u₀ ΔP) / (u₁ − u₀),
//!   even = (ℓ₀ + ℓ₁)(u₁ − u₀) / 2,
//! with P(u) = ∫₀ᵘ p and P₁(u) = ∫₀ᵘ x p(x) dx in closed form
//! ([`Density::cumulative`]). Unlike lines drawn across the band, this has
//! no spacing to resolve: a band of any width is split over pixels as its
//! area is.

use super::splat::clip_to_pixels;

/// A density across a band, p ≥ 0 on [0, 1] with ∫ p = 1 and mean `c`:
/// linear, p = 1 + 12(c − ½)(x − ½), for 1/3 ≤ c ≤ 2/3; p ∝ x^m with mean
/// (m + 1)/(m + 2) = c above, mirrored below. They meet at c = 2/3
/// (p = 2x), and c = ½ is the even density.
#[derive(Clone, Copy, Debug)]
pub struct Density {
    c: f64,
}

impl Density {
    /// The density with mean `c` (clamped to [0, 1]; ½ if not finite).
    pub fn with_mean(c: f64) -> Density {
        Density {
            c: if c.is_finite() {
                c.clamp(0.0, 1.0)
            } else {
                0.5
            },
        }
    }

    /// The even density.
    pub fn even() -> Density {
        Density { c: 0.5 }
    }

    /// Its mean, ∫ x p(x) dx.
    pub fn mean(&self) -> f64 {
        self.c
    }

    /// (P(u), P₁(u)) = (∫₀ᵘ p, ∫₀ᵘ x p(x) dx).
    pub fn cumulative(&self, u: f64) -> (f64, f64) {
        let u = u.clamp(0.0, 1.0);
        let c = self.c;
        if c < 0.5 {
            // p(x) = q(1 − x), q the density with mean 1 − c:
            // P(u) = 1 − Q(1 − u), P₁(u) = P(u) − (Q₁(1) − Q₁(1 − u)).
            let (q, q1) = Density { c: 1.0 - c }.cumulative(1.0 - u);
            let p = 1.0 - q;
            return (p, p - (1.0 - c - q1));
        }
        if c <= 2.0 / 3.0 {
            let b = 12.0 * (c - 0.5);
            let u2 = u * u;
            (
                u + 0.5 * b * (u2 - u),
                0.5 * u2 + b * (u2 * u / 3.0 - 0.25 * u2),
            )
        } else {
            let m = (2.0 * c - 1.0) / (1.0 - c).max(1e-12);
            let p = u.powf(m + 1.0);
            (p, (m + 1.0) / (m + 2.0) * p * u)
        }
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

/// Most breakpoints a band is cut at exactly; a band crossing more pixel
/// lines or corners than this (only one whose ends project far off, just in
/// front of the near plane) is cut into [`FALLBACK_CUTS`] even intervals
/// instead, each taken as affine.
const MOST_CUTS: usize = 64;
const FALLBACK_CUTS: usize = 16;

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

/// Splat the band from `lo` to `hi` with density `density` across it:
/// `emit(pixel, weighted, even)` for every pixel it covers (a pixel may be
/// emitted more than once; the sums are what count), as the module
/// comment defines them. Pixels off the `width` × `height` frame get
/// nothing.
pub fn splat_band(
    lo: Line,
    hi: Line,
    density: Density,
    (width, height): (usize, usize),
    scratch: &mut BandScratch,
    mut emit: impl FnMut(u32, f64, f64),
) {
    let corners = [lo.0, lo.1, hi.0, hi.1];
    if corners.iter().flatten().any(|v| !v.is_finite()) {
        return;
    }
    let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &corners {
        for a in 0..2 {
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
    }
    // The whole band inside one pixel (it is the convex hull of its
    // corners): ℓ(u) = |line(u)|, affine in u, so weighted = ℓ₀(1 − c) + ℓ₁c.
    if min[0].floor() == max[0].floor() && min[1].floor() == max[1].floor() {
        let (x, y) = (min[0].floor(), min[1].floor());
        if x >= 0.0 && y >= 0.0 && x < width as f64 && y < height as f64 {
            let (l0, l1) = (length(&lo), length(&hi));
            let c = density.mean();
            emit(
                (y as usize * width + x as usize) as u32,
                l0 * (1.0 - c) + l1 * c,
                0.5 * (l0 + l1),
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
    let mut at0 = density.cumulative(u0);
    clip(u0, here);
    for &u1 in &cuts[1..] {
        if u1 - u0 <= 1e-12 {
            continue;
        }
        clip(u1, next);
        let at1 = density.cumulative(u1);
        let dp = at1.0 - at0.0;
        let g = ((at1.1 - at0.1) - u0 * dp) / (u1 - u0);
        let (w0, w1, du) = (dp - g, g, u1 - u0);
        for &(pixel, l0) in here.iter() {
            let l1 = next.iter().find(|p| p.0 == pixel).map_or(0.0, |p| p.1);
            emit(pixel, l0 * w0 + l1 * w1, 0.5 * (l0 + l1) * du);
        }
        for &(pixel, l1) in next.iter() {
            if !here.iter().any(|p| p.0 == pixel) {
                emit(pixel, l1 * w1, 0.5 * l1 * du);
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

    /// Each density is non-negative, has ∫ p = 1 and mean c, and its
    /// first moment's cumulative is that of its density (checked by a
    /// fine midpoint rule of dP); c = ½ is the even density.
    #[test]
    fn densities_keep_flux_and_mean() {
        for i in 0..=100 {
            let d = Density::with_mean(i as f64 / 100.0);
            let c = d.mean();
            let (p1, m1) = d.cumulative(1.0);
            assert!((p1 - 1.0).abs() < 1e-12, "c {c}: ∫ p = {p1}");
            assert!((m1 - c).abs() < 1e-12, "c {c}: mean {m1}");
            let fine = 4000;
            let (mut prev, mut moment) = ((0.0, 0.0), 0.0);
            for k in 1..=fine {
                let x = k as f64 / fine as f64;
                let now = d.cumulative(x);
                assert!(now.0 >= prev.0 - 1e-15, "c {c}: P falls at {x}");
                moment += (now.0 - prev.0) * (x - 0.5 / fine as f64);
                // P₁ against the midpoint rule, cell by cell.
                if (0.02..=0.98).contains(&c) {
                    let cell = now.1 - prev.1;
                    let mid = (now.0 - prev.0) * (x - 0.5 / fine as f64);
                    assert!((cell - mid).abs() < 1e-6, "c {c} x {x}: {cell} vs {mid}");
                }
                prev = now;
            }
            if (0.02..=0.98).contains(&c) {
                assert!((moment - c).abs() < 1e-5, "c {c}: moment {moment}");
            }
        }
        let even = Density::even();
        for k in 0..=10 {
            let u = k as f64 / 10.0;
            let (p, p1) = even.cumulative(u);
            assert!((p - u).abs() < 1e-15 && (p1 - 0.5 * u * u).abs() < 1e-15);
        }
    }

    /// The band splat against many lines drawn across the band (the
    /// midpoint rule in u, each line split by exact length): for random
    /// parallelogram bands from 0.01 to 3 px wide and long, at any angle,
    /// some reaching off the frame, with densities of any mean, every
    /// pixel's weighted and even sums agree to 2e-6 of the band's length
    /// (measured 1.9e-7: the midpoint rule's own error over 20,000 lines),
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
            let density = Density::with_mean(rng.unit());
            let pixels = frame.0 * frame.1;
            let (mut weighted, mut even) = (vec![0.0; pixels], vec![0.0; pixels]);
            let mut scratch = BandScratch::default();
            splat_band(lo, hi, density, frame, &mut scratch, |p, w, e| {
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
}
