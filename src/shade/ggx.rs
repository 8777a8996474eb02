//! The GGX microfacet lobe as Cycles evaluates it (Blender 4.x), in a
//! local frame where the surface normal is +z.
//!
//! - Node roughness ρ maps to α = ρ² (Glossy, Metallic and Principled).
//! - D(h) = α² / (π (cos²θh (α² − 1) + 1)²)  (Walter et al. 2007, eq. 33).
//! - Height-correlated Smith masking-shadowing G2 = 1 / (1 + Λ(i) + Λ(o)),
//!   Λ(ω) = (√(1 + α² tan²θ) − 1) / 2  (Heitz 2014, eqs. 72 and 99).
//! - Single scattering f = D G2 F / (4 cos θi cos θo).
//! - "Multiscatter GGX" is energy compensation: the single-scattering lobe
//!   times 1/E(μo, α), E the directional albedo of single-scattering GGX,
//!   looked up bilinearly in a 32×32 table over μ = cos θo and ρ = √α, both
//!   on [0, 1]. We compute the table ourselves by quadrature
//!   ([`compute_albedo_table`]), and store it in the crate.

use std::f64::consts::PI;
use std::sync::OnceLock;

use glam::DVec3;
use rayon::prelude::*;

/// GGX normal distribution D(cos θh) for roughness α (not ρ).
pub fn distribution(cos_h: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let c2 = cos_h * cos_h;
    let d = c2 * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Smith Λ for GGX at cos θ.
pub fn lambda(cos: f64, alpha: f64) -> f64 {
    let c2 = (cos * cos).clamp(1e-300, 1.0);
    let tan2 = (1.0 - c2) / c2;
    ((1.0 + alpha * alpha * tan2).sqrt() - 1.0) / 2.0
}

/// Height-correlated Smith masking-shadowing G2(i, o).
pub fn g2(cos_i: f64, cos_o: f64, alpha: f64) -> f64 {
    1.0 / (1.0 + lambda(cos_i, alpha) + lambda(cos_o, alpha))
}

/// The single-scattering lobe with F = 1 times cos θi, D G2 / (4 cos θo),
/// from the cosines N·L = `nl` > 0, N·V = `nv` > 0 and N·H = `nh`, with one
/// division: Λ(c) = (√(c² + α²(1 − c²))/c − 1)/2 makes
/// G2 = 2 nl nv / (nv √(nl² (1 − α²) + α²) + nl √(nv² (1 − α²) + α²)),
/// and with D = α² / (π d²), d = nh² (α² − 1) + 1,
/// D G2 / (4 nv) = α² nl / (2π d² (nv √(…nl…) + nl √(…nv…))).
/// Equal to `distribution(nh, α) * g2(nl, nv, α) / (4 nv)` to rounding.
#[inline]
pub fn lobe_cos(nl: f64, nv: f64, nh: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let d = nh * nh * (a2 - 1.0) + 1.0;
    let root_l = (nl * nl * (1.0 - a2) + a2).sqrt();
    let root_v = (nv * nv * (1.0 - a2) + a2).sqrt();
    a2 * nl / (2.0 * PI * d * d * (nv * root_l + nl * root_v))
}

/// Single-scattering GGX reflection with F = 1, for unit directions `i`
/// (to the light) and `o` (to the viewer) in the local frame (normal +z).
/// Zero below the surface. Symmetric in i and o.
pub fn single_scatter(i: DVec3, o: DVec3, alpha: f64) -> f64 {
    let (ci, co) = (i.z, o.z);
    if ci <= 0.0 || co <= 0.0 {
        return 0.0;
    }
    let h = (i + o).normalize();
    distribution(h.z, alpha) * g2(ci, co, alpha) / (4.0 * ci * co)
}

/// The unit direction at polar angle `theta` from +z and azimuth `phi`.
pub fn spherical_direction(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// Gauss–Legendre nodes and weights on [0, 1] (Golub–Welsch by Newton on
/// the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let mut x = (PI * (k as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for j in 2..=n {
                let p2 = ((2 * j - 1) as f64 * x * p1 - (j - 1) as f64 * p0) / j as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let step = p1 / dp;
            x -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push(((1.0 - x) / 2.0, w / 2.0));
    }
    out
}

/// Directional albedo of single-scattering GGX with F = 1:
/// E(μ, α) = ∫ f(i, o) cos θi dωi, for cos θo = μ.
///
/// Integrated over the half vector, sampled by D cos θh: with
/// cos²θh = (1 − ξ) / (1 + (α² − 1) ξ), D cos θh dωh = dξ dφ / 2π and
/// dωi = 4 (o·h) dωh, so E = ∫∫ G2 (o·h) / (μ cos θh) dξ dφ/2π over the
/// h whose reflection i = 2(o·h)h − o is above the surface. Gauss–Legendre
/// in ξ and φ (the integrand is even in φ).
pub fn albedo(mu: f64, alpha: f64) -> f64 {
    if alpha < 1e-5 {
        return 1.0; // a mirror reflects everything
    }
    let mu_c = mu.clamp(1e-4, 1.0);
    half_vector_integral(mu, alpha, |cos_i, _| g2(cos_i, mu_c, alpha))
}

/// ∫∫ w(cos θi, o·h) (o·h) / (μ cos θh) dξ dφ/2π over the half vectors h
/// (sampled by D cos θh, as in [`albedo`]) whose reflection i lies above
/// the surface, for cos θo = `mu` (clamped to 1e-4, as Cycles' tables).
///
/// With w = G2 this is the albedo E; with w = G1(o) f(o·h) it is the mean
/// of f over visible-normal samples, which is how Cycles tabulates its
/// Fresnel interpolation factors.
pub fn half_vector_integral(mu: f64, alpha: f64, w: impl Fn(f64, f64) -> f64) -> f64 {
    let mu = mu.clamp(1e-4, 1.0);
    let o = DVec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
    let nodes = gauss_nodes();
    let a2 = alpha * alpha;
    let half = |xi: f64, phi: f64| {
        let c2 = (1.0 - xi) / (1.0 + (a2 - 1.0) * xi);
        let (ch, sh) = (c2.sqrt(), (1.0 - c2).max(0.0).sqrt());
        DVec3::new(sh * phi.cos(), sh * phi.sin(), ch)
    };
    // i = 2(o·h)h − o is above the surface for ξ below a horizon ξmax(φ).
    // Integrating over [0, ξmax] rather than [0, 1] with a cut keeps
    // Gauss–Legendre accurate: without the split the albedo's error at
    // ρ = 0.3 was 3.5e-4.
    let valid = |xi: f64, phi: f64| {
        let h = half(xi, phi);
        let oh = o.dot(h);
        oh > 0.0 && 2.0 * oh * h.z - mu > 0.0
    };
    let mut sum = 0.0;
    for &(u, wp) in nodes {
        let phi = PI * u;
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if valid(mid, phi) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let xmax = lo;
        for &(x, wx) in nodes {
            let h = half(x * xmax, phi);
            let oh = o.dot(h);
            let i = 2.0 * oh * h - o;
            if oh <= 0.0 || i.z <= 0.0 {
                continue;
            }
            // φ over [0, π] counted twice; dφ/2π → weight wp·π·2/2π = wp.
            sum += wx * xmax * wp * w(i.z, oh) * oh / (mu * h.z);
        }
    }
    sum
}

fn gauss_nodes() -> &'static [(f64, f64)] {
    static NODES: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    NODES.get_or_init(|| gauss_legendre(96))
}

/// Table size, as Cycles' (32 × 32 over μ and ρ = √α).
pub const TABLE_SIZE: usize = 32;

/// The albedo table: `[ρ index][μ index]`, node k at k / 31, as stored in
/// `shade::tables` (computed by [`compute_albedo_table`]).
pub fn albedo_table() -> &'static [[f64; TABLE_SIZE]; TABLE_SIZE] {
    &super::tables::ALBEDO
}

/// Compute the albedo table by quadrature, rows in parallel (about 0.2 s
/// of work): E at μ = m/31 and ρ = r/31.
pub fn compute_albedo_table() -> Box<[[f64; TABLE_SIZE]; TABLE_SIZE]> {
    let mut t = Box::new([[0.0; TABLE_SIZE]; TABLE_SIZE]);
    let step = 1.0 / (TABLE_SIZE - 1) as f64;
    t.par_iter_mut().enumerate().for_each(|(r, row)| {
        let rho = r as f64 * step;
        for (m, e) in row.iter_mut().enumerate() {
            *e = albedo(m as f64 * step, rho * rho);
        }
    });
    t
}

/// E(μ, α) looked up bilinearly in [`albedo_table`], as Cycles does.
pub fn albedo_lookup(mu: f64, alpha: f64) -> f64 {
    let t = albedo_table();
    let n = (TABLE_SIZE - 1) as f64;
    let x = mu.clamp(0.0, 1.0) * n;
    let y = alpha.max(0.0).sqrt().clamp(0.0, 1.0) * n;
    let (x0, y0) = (x.floor().min(n - 1.0), y.floor().min(n - 1.0));
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as usize, y0 as usize);
    let row = |r: usize| t[r][x0] * (1.0 - fx) + t[r][x0 + 1] * fx;
    row(y0) * (1.0 - fy) + row(y0 + 1) * fy
}

/// The μ nodes of the table (k/31), where [`albedo_lookup`] has kinks.
pub fn table_nodes() -> Vec<f64> {
    (0..TABLE_SIZE)
        .map(|k| k as f64 / (TABLE_SIZE - 1) as f64)
        .collect()
}

/// The average albedo E_avg(ρ) = ∫₀¹ 2μ E(μ, ρ²) dμ at the 32 nodes
/// ρ = k/31, as Cycles' `ggx_Eavg` table: the exact integral of 2μ times
/// the albedo table's piecewise-linear E(μ) (within 1e-4 of the integral
/// of the exact E; Cycles' own table is a Monte Carlo estimate).
pub fn average_albedo_table() -> &'static [f64; TABLE_SIZE] {
    static TABLE: OnceLock<[f64; TABLE_SIZE]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let table = albedo_table();
        let h = 1.0 / (TABLE_SIZE - 1) as f64;
        let mut t = [0.0; TABLE_SIZE];
        for (r, e) in t.iter_mut().enumerate() {
            // ∫ 2μ (a (1 − s) + b s) dμ over [μ0, μ0 + h], μ = μ0 + s h.
            *e = (0..TABLE_SIZE - 1)
                .map(|k| {
                    let (a, b) = (table[r][k], table[r][k + 1]);
                    let m0 = k as f64 * h;
                    2.0 * h * (a * (m0 / 2.0 + h / 6.0) + b * (m0 / 2.0 + h / 3.0))
                })
                .sum();
        }
        t
    })
}

/// E_avg(α), looked up linearly over ρ = √α as Cycles does.
pub fn average_albedo_lookup(alpha: f64) -> f64 {
    let t = average_albedo_table();
    let n = (TABLE_SIZE - 1) as f64;
    let x = alpha.max(0.0).sqrt().clamp(0.0, 1.0) * n;
    let x0 = x.floor().min(n - 1.0);
    let f = x - x0;
    t[x0 as usize] * (1.0 - f) + t[x0 as usize + 1] * f
}

/// Kulla and Conty's multiple-scattering factor for a lobe whose average
/// single-scattering Fresnel is `fss` (Cycles' `microfacet_ggx_preserve_energy`):
/// 1 + F_ms (1 − E)/E with F_ms = F_ss E_avg / (1 − F_ss (1 − E_avg)).
/// With F_ss = 1 it is 1/E, the white lobe's [`multiscatter_factor`].
pub fn multiscatter_factor_coloured(mu_o: f64, alpha: f64, fss: f64) -> f64 {
    multiscatter_from(
        albedo_lookup(mu_o, alpha),
        average_albedo_lookup(alpha),
        fss,
    )
}

/// [`multiscatter_factor_coloured`] from E and E_avg already looked up:
/// 1 + F_ms (1 − E)/E.
#[inline]
pub fn multiscatter_from(e: f64, e_avg: f64, fss: f64) -> f64 {
    let e = e.max(1e-6);
    1.0 + multiscatter_fms(e_avg, fss) * (1.0 - e) / e
}

/// F_ms = F_ss E_avg / (1 − F_ss (1 − E_avg)), the part of the
/// multiscatter factor that does not depend on the view.
#[inline]
pub fn multiscatter_fms(e_avg: f64, fss: f64) -> f64 {
    fss * e_avg / (1.0 - fss * (1.0 - e_avg))
}

/// The multiscatter compensation factor of a white (F = 1) lobe: 1/E(μo, α).
pub fn multiscatter_factor(mu_o: f64, alpha: f64) -> f64 {
    1.0 / albedo_lookup(mu_o, alpha).max(1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-division lobe is D G2 / (4 N·V) to rounding, over
    /// roughness and every cosine from grazing to normal.
    #[test]
    fn lobe_cos_is_d_g2_over_four_nv() {
        let mut worst = 0.0f64;
        for alpha in [1e-3, 0.0025, 0.02, 0.09, 0.25, 0.5, 1.0] {
            for i in 1..=40 {
                let nl = i as f64 / 40.0;
                for j in 1..=40 {
                    let nv = (j as f64 / 40.0).powi(2);
                    for k in 0..=20 {
                        let nh = k as f64 / 20.0;
                        let old = distribution(nh, alpha) * g2(nl, nv, alpha) / (4.0 * nv);
                        let new = lobe_cos(nl, nv, nh, alpha);
                        worst = worst.max(((new - old) / old).abs());
                    }
                }
            }
        }
        assert!(worst < 1e-13, "worst relative difference {worst:e}");
    }

    use super::spherical_direction as dir;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let nodes = gauss_legendre(8);
        let integral: f64 = nodes.iter().map(|(x, w)| w * x.powi(15)).sum();
        assert!((integral - 1.0 / 16.0).abs() < 1e-14);
    }

    #[test]
    fn distribution_is_normalised() {
        // ∫ D(h) cos θh dωh = 1 (the projected microfacet area).
        for alpha in [0.05, 0.2, 0.5, 1.0] {
            let nodes = gauss_legendre(400);
            let integral: f64 = nodes
                .iter()
                .map(|&(u, w)| {
                    let theta = u * PI / 2.0;
                    w * PI / 2.0
                        * distribution(theta.cos(), alpha)
                        * theta.cos()
                        * theta.sin()
                        * 2.0
                        * PI
                })
                .sum();
            assert!((integral - 1.0).abs() < 2e-3, "alpha {alpha}: {integral}");
        }
    }

    #[test]
    fn single_scatter_is_reciprocal() {
        for alpha in [0.05, 0.3, 0.8] {
            for (a, b) in [
                ((0.3, 0.1), (1.1, 2.0)),
                ((0.9, 1.0), (0.2, 4.0)),
                ((1.4, 0.0), (1.3, 3.1)),
            ] {
                let (i, o) = (dir(a.0, a.1), dir(b.0, b.1));
                let (f1, f2) = (single_scatter(i, o, alpha), single_scatter(o, i, alpha));
                assert!((f1 - f2).abs() <= 1e-12 * f1.abs().max(1.0), "{f1} vs {f2}");
            }
        }
    }

    /// White furnace: single scattering loses energy (E ≤ 1, with equality
    /// only for a mirror); the compensated lobe reflects all of it.
    #[test]
    fn white_furnace() {
        for rho in [0.1, 0.3, 0.5, 0.8, 1.0] {
            let alpha = rho * rho;
            for mu in [0.05, 0.3, 0.7, 1.0] {
                let e = albedo(mu, alpha);
                assert!(e <= 1.0 + 1e-9 && e > 0.3, "E({mu}, {alpha}) = {e}");
                assert!(
                    (e * multiscatter_factor(mu, alpha) - 1.0).abs() < 0.02,
                    "compensated albedo at {mu}, {alpha}"
                );
            }
        }
        assert!((albedo(0.8, 0.0) - 1.0).abs() < 1e-12);
    }

    /// Cycles' multiscatter factors at normal incidence. Measured with
    /// Blender 4.5.15: a white Glossy BSDF plane seen straight down by an
    /// orthographic camera, rendered with Multiscatter GGX and with GGX at
    /// the same seed; the per-pixel ratio is 1.0925577 at ρ = 0.5 and
    /// 1.0095940 at ρ = 0.3 (spread 1e-7). The commonly quoted 1.0925 and
    /// 1.0100 are these, rounded. Rerun: `PYTHON plugins/blender/measure_cycles.py
    /// multiscatter`. Tolerance 2e-5: Cycles' own table is a
    /// float32 Monte Carlo estimate printed to six decimals.
    #[test]
    fn multiscatter_factors_match_cycles() {
        let f05 = multiscatter_factor(1.0, 0.25);
        let f03 = multiscatter_factor(1.0, 0.09);
        assert!((f05 - 1.092_557_7).abs() < 2e-5, "ρ 0.5: {f05}");
        assert!((f03 - 1.009_594_0).abs() < 2e-5, "ρ 0.3: {f03}");
    }

    /// The albedo quadrature against a fine midpoint rule at normal
    /// incidence, where E = ∫₀^ξmax 1/(1 + Λ(i)) dξ in one dimension.
    #[test]
    fn albedo_quadrature_converges() {
        for rho in [0.1f64, 0.3, 0.5, 0.9] {
            let alpha = rho * rho;
            let a2 = alpha * alpha;
            let xmax = 1.0 / (1.0 + a2);
            let n = 200_000;
            let reference: f64 = (0..n)
                .map(|k| {
                    let xi = (k as f64 + 0.5) / n as f64 * xmax;
                    let c2 = (1.0 - xi) / (1.0 + (a2 - 1.0) * xi);
                    1.0 / (1.0 + lambda(2.0 * c2 - 1.0, alpha))
                })
                .sum::<f64>()
                * xmax
                / n as f64;
            let e = albedo(1.0, alpha);
            assert!((e - reference).abs() < 2e-6, "ρ {rho}: {e} vs {reference}");
        }
    }
}
