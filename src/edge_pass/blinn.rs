//! The paper's lobe in closed form: Blinn's D = cos^k of the angle between
//! N and H. On the fillet, cos α = cos α0 · cos(φ − φ_H) (Saito, Shinya and
//! Takahashi, eq. 7), so the flux needs ∫ cos^k ψ dψ over the visible part
//! of [φ0 − φ_H, φ1 − φ_H], clipped to |ψ| < π/2 where the lobe is nonzero
//! (eq. 8). For integer k the reduction formula gives it exactly; for any
//! real k ≥ 0 the incomplete beta function:
//!
//!   ∫₀^ψ cos^k t dt = ½ B(sin²ψ; ½, (k + 1)/2)   for 0 ≤ ψ ≤ π/2.

use std::f64::consts::PI;

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..500 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularized incomplete beta function I_x(a, b), 0 ≤ x ≤ 1.
pub fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(x, a, b) / a
    } else {
        1.0 - front * beta_cf(1.0 - x, b, a) / b
    }
}

/// ∫₀^ψ cos^k t dt for |ψ| ≤ π/2 and real k ≥ 0 (odd in ψ).
pub fn cos_power_antiderivative(k: f64, psi: f64) -> f64 {
    let p = psi.clamp(-PI / 2.0, PI / 2.0);
    if k.fract() == 0.0 && k <= 64.0 {
        // Reduction: I_k = cos^(k−1) ψ sin ψ / k + (k − 1)/k · I_(k−2),
        // I_0 = ψ, I_1 = sin ψ.
        let (s, c) = p.sin_cos();
        let n = k as u32;
        let (mut value, mut m) = if n % 2 == 0 { (p, 0) } else { (s, 1) };
        while m < n {
            m += 2;
            let mf = m as f64;
            value = c.powi(m as i32 - 1) * s / mf + (mf - 1.0) / mf * value;
        }
        return value;
    }
    // ½ B(sin²ψ; ½, (k+1)/2) = ½ B(½, (k+1)/2) · I_{sin²ψ}(½, (k+1)/2).
    let (a, b) = (0.5, (k + 1.0) / 2.0);
    let full_beta = (ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)).exp();
    p.signum() * 0.5 * full_beta * incomplete_beta(p.sin().powi(2), a, b)
}

/// ∫ cos^k ψ dψ over [lo, hi] ∩ [−π/2, π/2] (zero where cos ψ ≤ 0): the
/// paper's eq. 8 without its constant factors.
pub fn cos_power_integral(k: f64, lo: f64, hi: f64) -> f64 {
    let (a, b) = (lo.max(-PI / 2.0), hi.min(PI / 2.0));
    if a >= b {
        return 0.0;
    }
    cos_power_antiderivative(k, b) - cos_power_antiderivative(k, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Composite Simpson on a fine grid, the reference for the closed forms.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for i in 1..n {
            s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    #[test]
    fn gamma_and_beta_known_values() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-13);
        // I_x(1, 1) = x, I_x(a, 1) = x^a.
        assert!((incomplete_beta(0.3, 1.0, 1.0) - 0.3).abs() < 1e-13);
        assert!((incomplete_beta(0.3, 2.5, 1.0) - 0.3f64.powf(2.5)).abs() < 1e-13);
    }

    #[test]
    fn closed_forms_match_quadrature() {
        for k in [0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 64.0, 7.5, 33.3, 250.0] {
            for (lo, hi) in [
                (-0.3, 0.9),
                (0.1, 1.5),
                (-1.5, 1.5),
                (-2.0, 0.2),
                (0.5, 3.0),
            ] {
                let exact = cos_power_integral(k, lo, hi);
                let f = |t: f64| t.cos().max(0.0).powf(k);
                let (a, b) = (f64::max(lo, -PI / 2.0), f64::min(hi, PI / 2.0));
                let reference = simpson(f, a, b, 200_000);
                assert!(
                    (exact - reference).abs() <= 1e-9 * reference.abs().max(1e-3),
                    "k {k} [{lo}, {hi}]: {exact} vs {reference}"
                );
            }
        }
        // Integer and real paths agree where both apply.
        let (int_path, real_path) = (cos_power_antiderivative(20.0, 0.7), {
            let (a, b) = (0.5, 10.5);
            0.5 * (ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)).exp()
                * incomplete_beta(0.7f64.sin().powi(2), a, b)
        });
        assert!(
            (int_path - real_path).abs() < 1e-12,
            "{int_path} vs {real_path}"
        );
    }
}
