//! The φ-integral of the edge pass: a fillet's specular reflection summed
//! over its normal angle.
//!
//! In the fillet's edge frame (T along the edge, U = nA, W = T × U) the
//! normal at angle φ is N(φ) = cos φ U + sin φ W. For light and view
//! directions L and V and their half vector H, every dot product with N is
//! a shifted cosine: N·X = |X⊥| cos(φ − φ_X), X⊥ the part of X across the
//! edge. The flux per pixel length of a point light is (physics notes, §2)
//!
//!   S_e = (I r / (4 d² p sin γ)) ∫ D(N·H) G2(N·L, N·V) F(H·L) M(N·V) dφ,
//!
//! over [φ0, φ1] where N·L > 0 and N·V > 0, with M the multiscatter
//! compensation. [`lobe_integral`] computes the integral: Gauss–Legendre
//! on pieces split at the lobe's peak φ_H and widened geometrically from
//! it, each piece scaled to the lobe's width α/|H⊥|.

use std::f64::consts::PI;
use std::sync::OnceLock;

use glam::DVec3;

use crate::shade::ggx;

/// A fillet's normal sweep in its edge frame.
#[derive(Clone, Copy, Debug)]
pub struct Sweep {
    /// U = nA.
    pub u: DVec3,
    /// W = T × U.
    pub w: DVec3,
    /// [φ0, φ1] in radians, φ1 − φ0 < π.
    pub phi: [f64; 2],
}

/// Angle and length of X's part across the edge: X·N(φ) = len·cos(φ − angle).
fn across(sweep: &Sweep, x: DVec3) -> (f64, f64) {
    let (a, b) = (x.dot(sweep.u), x.dot(sweep.w));
    (super::trig::atan2(b, a), (a * a + b * b).sqrt())
}

/// The sub-interval of [lo, hi] where cos(φ − centre) > 0, if any.
/// [lo, hi] is shorter than π, so the intersection is one interval.
fn facing(lo: f64, hi: f64, centre: f64) -> Option<(f64, f64)> {
    // Shift the half circle (centre ± π/2) next to [lo, hi].
    let mid = 0.5 * (lo + hi);
    let c = centre + (2.0 * PI) * ((mid - centre) / (2.0 * PI)).round();
    let (a, b) = (lo.max(c - PI / 2.0), hi.min(c + PI / 2.0));
    (a < b).then_some((a, b))
}

/// The part of the sweep that faces both the light and the viewer.
pub fn visible_range(sweep: &Sweep, l: DVec3, v: DVec3) -> Option<(f64, f64)> {
    let (phi_l, len_l) = across(sweep, l);
    let (phi_v, len_v) = across(sweep, v);
    if len_l <= 0.0 || len_v <= 0.0 {
        return None;
    }
    let (a, b) = facing(sweep.phi[0], sweep.phi[1], phi_l)?;
    facing(a, b, phi_v)
}

/// The ratio of the geometric steps out from a singularity (the lobe's
/// peak, the ends of a visible range). A piece [s, 4s] beside a pole at 0
/// has Bernstein ratio ρ = 3 (the pole lies 2/3 of its half-length beyond
/// its near end), so 13 Gauss–Legendre nodes reach 1e-6, within the 16 a
/// piece may take; two steps of 2 span the same and need 8 nodes each
/// (ρ ≈ 5.8). Measured on the 340k assembly with a temporary counter:
/// 8.19M BSDF evaluations with steps of 2, 6.48M with 4, 6.08M with 4 from
/// the peak and 8 from the ends (where 8 would need more than 16 nodes);
/// `sweep_matches_adaptive_quadrature` prints the mean count per sweep.
pub const STEP_RATIO: f64 = 4.0;

/// Quadrature breakpoints over [a, b] for a lobe peaked at `peak` with
/// width `width` in φ: a, b, the peak and peak ± width·(1, 4, 16, …)
/// (steps of [`STEP_RATIO`]), the ones inside (a, b), unsorted.
pub fn peak_cuts(a: f64, b: f64, peak: f64, width: f64) -> Vec<f64> {
    // Room for the usual count of cuts (the peak's steps, then the steps
    // from the ends that the caller adds).
    let mut cuts = Vec::with_capacity(32);
    peak_cuts_into(&mut cuts, a, b, peak, width);
    cuts
}

/// [`peak_cuts`] into `cuts` (cleared first).
pub fn peak_cuts_into(cuts: &mut Vec<f64>, a: f64, b: f64, peak: f64, width: f64) {
    cuts.clear();
    cuts.extend([a, b]);
    let mut step = 0.0;
    for k in 0..40 {
        for p in [peak - step, peak + step] {
            if p > a && p < b {
                cuts.push(p);
            }
        }
        step = width * STEP_RATIO.powi(k);
        if peak - step <= a && peak + step >= b {
            break;
        }
    }
}

fn nodes() -> &'static [(f64, f64)] {
    static NODES: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    NODES.get_or_init(|| ggx::gauss_legendre(16))
}

/// The specular lobe integrated over the sweep.
#[derive(Clone, Copy)]
pub struct Lobe<'a> {
    /// GGX roughness α (= ρ²).
    pub alpha: f64,
    /// F(H·L), constant over the sweep since H is.
    pub fresnel: f64,
    /// The multiscatter compensation M(N·V).
    pub ms: &'a dyn Fn(f64) -> f64,
    /// The values of N·V where `ms` is only piecewise smooth (the nodes of
    /// a bilinear table).
    pub ms_kinks: &'a [f64],
}

/// The integrand at φ: D(N·H) G2(N·L, N·V) F M(N·V), zero where the
/// normal faces away from the light or the viewer. `h` is the half vector
/// of `l` and `v`.
pub fn integrand(sweep: &Sweep, l: DVec3, v: DVec3, h: DVec3, lobe: &Lobe, phi: f64) -> f64 {
    let n = phi.cos() * sweep.u + phi.sin() * sweep.w;
    let (nl, nv) = (n.dot(l), n.dot(v));
    if nl <= 0.0 || nv <= 0.0 {
        return 0.0;
    }
    ggx::distribution(n.dot(h), lobe.alpha)
        * ggx::g2(nl, nv, lobe.alpha)
        * lobe.fresnel
        * (lobe.ms)(nv)
}

/// ∫ D G2 F M dφ over the visible part of the sweep, for unit `l` and `v`
/// pointing away from the surface.
///
/// Pieces: the visible range is cut at φ_H and at φ_H ± w·(1, 2, 4, …),
/// w = max(α, 1e-4)/|H⊥| the lobe's width in φ, and where N·V crosses a
/// kink of `ms`; each piece gets 16-point Gauss–Legendre. Relative error
/// below 1e-5 against adaptive quadrature over roughness 0.05–1 and turning
/// angles 10°–170° (tested); without the kink cuts the table's corners cost
/// up to 2.4e-4.
pub fn lobe_integral(sweep: &Sweep, l: DVec3, v: DVec3, lobe: &Lobe) -> f64 {
    let Some((a, b)) = visible_range(sweep, l, v) else {
        return 0.0;
    };
    let h = (l + v).normalize();
    let (phi_h, len_h) = across(sweep, h);
    let width = lobe.alpha.max(1e-4) / len_h.max(1e-9);
    // Breakpoints: the peak (moved next to [a, b]) and geometric steps out.
    let peak = phi_h + (2.0 * PI) * ((0.5 * (a + b) - phi_h) / (2.0 * PI)).round();
    let mut cuts = peak_cuts(a, b, peak, width);
    // N·V = |V⊥| cos(φ − φ_V) crosses each kink at φ_V ± acos(kink/|V⊥|).
    let (phi_v, len_v) = across(sweep, v);
    let centre_v = phi_v + (2.0 * PI) * ((0.5 * (a + b) - phi_v) / (2.0 * PI)).round();
    for &k in lobe.ms_kinks {
        if k > 0.0 && k < len_v {
            let off = (k / len_v).acos();
            for p in [centre_v - off, centre_v + off] {
                if p > a && p < b {
                    cuts.push(p);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let f = |phi: f64| integrand(sweep, l, v, h, lobe, phi);
    let mut sum = 0.0;
    for pair in cuts.windows(2) {
        let (lo, hi) = (pair[0], pair[1]);
        let len = hi - lo;
        for &(x, wgt) in nodes() {
            sum += wgt * len * f(lo + x * len);
        }
    }
    sum
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Adaptive Gauss–Kronrod (G7, K15) to a relative tolerance: the
    /// reference the fast quadrature is checked against.
    pub(crate) fn adaptive(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64, depth: u32) -> f64 {
        const XK: [f64; 8] = [
            0.991_455_371_120_812_6,
            0.949_107_912_342_758_5,
            0.864_864_423_359_769_1,
            0.741_531_185_599_394_4,
            0.586_087_235_467_691_1,
            0.405_845_151_377_397_2,
            0.207_784_955_007_898_5,
            0.0,
        ];
        const WK: [f64; 8] = [
            0.022_935_322_010_529_22,
            0.063_092_092_629_978_55,
            0.104_790_010_322_250_2,
            0.140_653_259_715_525_9,
            0.169_004_726_639_267_9,
            0.190_350_578_064_785_4,
            0.204_432_940_075_298_9,
            0.209_482_141_084_728,
        ];
        const WG: [f64; 4] = [
            0.129_484_966_168_869_7,
            0.279_705_391_489_276_7,
            0.381_830_050_505_118_9,
            0.417_959_183_673_469_4,
        ];
        let (c, hl) = (0.5 * (a + b), 0.5 * (b - a));
        let (mut k, mut g) = (0.0, 0.0);
        for i in 0..8 {
            if i == 7 {
                let fc = f(c);
                k += WK[7] * fc;
                g += WG[3] * fc;
            } else {
                let s = f(c - hl * XK[i]) + f(c + hl * XK[i]);
                k += WK[i] * s;
                if i % 2 == 1 {
                    g += WG[i / 2] * s;
                }
            }
        }
        let (k, g) = (k * hl, g * hl);
        if depth == 0 || (k - g).abs() <= tol * k.abs().max(1e-300) {
            return k;
        }
        adaptive(f, a, c, tol, depth - 1) + adaptive(f, c, b, tol, depth - 1)
    }

    use crate::shade::ggx::spherical_direction as dir;

    #[test]
    fn visible_range_is_the_part_facing_both() {
        // A 90° edge along z: U = x, W = y (T = z), normals sweep x → y.
        let s = Sweep {
            u: DVec3::X,
            w: DVec3::Y,
            phi: [0.0, PI / 2.0],
        };
        // Light along x, viewer along y: the whole quarter faces both.
        assert_eq!(visible_range(&s, DVec3::X, DVec3::Y), Some((0.0, PI / 2.0)));
        // Viewer along −x: only normals with N·(−x) > 0 — none of them.
        assert_eq!(visible_range(&s, DVec3::Y, -DVec3::X), None);
        // Viewer at 135°: normals from 45° to 90° face it.
        let v = DVec3::new(-1.0, 1.0, 0.0).normalize();
        let (a, b) = visible_range(&s, DVec3::Y, v).unwrap();
        assert!((a - PI / 4.0).abs() < 1e-12 && (b - PI / 2.0).abs() < 1e-12);
    }

    /// The sweep of the issue: node roughness ρ 0.05–1 (α = ρ² from 0.0025),
    /// light and view directions
    /// all round, turning angles 10°–170°; relative error ≤ 1e-5 against
    /// adaptive quadrature at 1e-12.
    #[test]
    fn lobe_integral_matches_adaptive_quadrature() {
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for &rho in &[0.05f64, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0] {
            let alpha = rho * rho;
            let kinks = ggx::table_nodes();
            for &turn_deg in &[10.0f64, 45.0, 90.0, 135.0, 170.0] {
                let turn = turn_deg.to_radians();
                let s = Sweep {
                    u: DVec3::X,
                    w: DVec3::Y,
                    phi: [0.0, turn],
                };
                for i in 0..6 {
                    for j in 0..6 {
                        let l = dir(0.3 + 0.45 * i as f64, 0.2 + 1.1 * j as f64);
                        let v = dir(1.4 - 0.2 * j as f64, 1.7 + 0.9 * i as f64);
                        let ms = |nv: f64| ggx::multiscatter_factor(nv, alpha);
                        let lobe = Lobe {
                            alpha,
                            fresnel: 0.9,
                            ms: &ms,
                            ms_kinks: &kinks,
                        };
                        let fast = lobe_integral(&s, l, v, &lobe);
                        let Some((a, b)) = visible_range(&s, l, v) else {
                            continue;
                        };
                        let h = (l + v).normalize();
                        let f = |phi: f64| integrand(&s, l, v, h, &lobe, phi);
                        let reference = adaptive(&f, a, b, 1e-12, 40);
                        if reference > 1e-12 {
                            worst = worst.max(((fast - reference) / reference).abs());
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(
            checked > 300,
            "only {checked} configurations had light on the fillet"
        );
        eprintln!("lobe integral: worst relative error {worst:e} over {checked} configurations");
        assert!(worst <= 1e-5, "worst relative error {worst:e}");
    }
}
