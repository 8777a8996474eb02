//! Fresnel terms of the Principled BSDF as Cycles builds it for a glTF
//! material (Blender 4.x):
//! - dielectric: the exact unpolarised Fresnel reflectance of a smooth
//!   interface (IOR 1.5 by default, so F0 = 0.04);
//! - metal: the F82-tint model of Kutz et al., "Novel aspects of the Adobe
//!   Standard Material" (2021): Schlick's curve from F0 = base colour, minus
//!   a·μ(1 − μ)⁶, with `a` set so that at μ̄ = 1/7 (about 82°) the curve is
//!   the tint times Schlick's value there. A white tint gives plain Schlick.

/// Exact Fresnel reflectance of unpolarised light arriving at cos θ = `cos_i`
/// (≥ 0) on an interface of relative index `eta` (outside → inside); 1 under
/// total internal reflection.
#[inline]
pub fn dielectric(cos_i: f64, eta: f64) -> f64 {
    let c = cos_i.clamp(0.0, 1.0);
    let g2 = eta * eta - 1.0 + c * c;
    if g2 < 0.0 {
        return 1.0;
    }
    // Walter et al. 2007, eq. 22: with g = √(η² − 1 + c²),
    // F = ½ ((g − c)/(g + c))² (1 + ((c(g + c) − 1)/(c(g − c) + 1))²),
    // over one common denominator: with p = c(g − c) + 1, q = c(g + c) − 1,
    // F = ½ (g − c)² (p² + q²) / ((g + c)² p²).
    let g = g2.sqrt();
    let (minus, plus) = (g - c, g + c);
    let (p, q) = (c * minus + 1.0, c * plus - 1.0);
    0.5 * minus * minus * (p * p + q * q) / (plus * plus * p * p)
}

/// F0 of a dielectric of index `eta` at normal incidence: ((η − 1)/(η + 1))².
pub fn f0_from_ior(eta: f64) -> f64 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// Schlick's approximation from `f0` at cos θ = `mu`.
#[inline]
pub fn schlick(f0: f64, mu: f64) -> f64 {
    let m = (1.0 - mu.clamp(0.0, 1.0)).powi(5);
    f0 + (1.0 - f0) * m
}

/// The F82-tint metallic Fresnel for one colour channel: base colour `f0`,
/// specular tint `tint`, at cos θ = `mu` between the half vector and the
/// light. Clamped to [0, 1].
pub fn f82_tint(f0: f64, tint: f64, mu: f64) -> f64 {
    const MU_BAR: f64 = 1.0 / 7.0;
    // a = F_schlick(μ̄)(1 − tint) / (μ̄ (1 − μ̄)⁶), with μ̄(1 − μ̄)⁶ = 6⁶/7⁷.
    let a = schlick(f0, MU_BAR) * (1.0 - tint) / (MU_BAR * (1.0 - MU_BAR).powi(6));
    let m = mu.clamp(0.0, 1.0);
    (schlick(f0, m) - a * m * (1.0 - m).powi(6)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_known_values() {
        // Normal incidence: ((η − 1)/(η + 1))² = 0.04 for η = 1.5.
        assert!((dielectric(1.0, 1.5) - 0.04).abs() < 1e-12);
        assert!((f0_from_ior(1.5) - 0.04).abs() < 1e-15);
        // Grazing incidence reflects everything.
        assert!((dielectric(0.0, 1.5) - 1.0).abs() < 1e-12);
        // At Brewster's angle, tan θB = η, only s-polarised light reflects:
        // F = ½ Rs with Rs = ((cos θi − η cos θt)/(cos θi + η cos θt))².
        let theta_b = 1.5f64.atan();
        let (ci, st) = (theta_b.cos(), theta_b.sin() / 1.5);
        let ct = (1.0 - st * st).sqrt();
        let rs = ((ci - 1.5 * ct) / (ci + 1.5 * ct)).powi(2);
        assert!((dielectric(ci, 1.5) - 0.5 * rs).abs() < 1e-12);
        // Total internal reflection from the dense side.
        assert_eq!(dielectric(0.3, 1.0 / 1.5), 1.0);
    }

    #[test]
    fn f82_tint_reduces_to_schlick_with_a_white_tint_and_hits_its_target() {
        for mu in [0.0, 0.1, 0.5, 0.9, 1.0] {
            assert!((f82_tint(0.8, 1.0, mu) - schlick(0.8, mu)).abs() < 1e-15);
        }
        // At μ̄ = 1/7 the tinted curve is tint × Schlick.
        let (f0, tint) = (0.9, 0.6);
        let target = tint * schlick(f0, 1.0 / 7.0);
        assert!((f82_tint(f0, tint, 1.0 / 7.0) - target).abs() < 1e-12);
        // Normal and grazing incidence are untouched by the tint.
        assert!((f82_tint(f0, tint, 1.0) - f0).abs() < 1e-12);
        assert!((f82_tint(f0, tint, 0.0) - 1.0).abs() < 1e-12);
    }
}
