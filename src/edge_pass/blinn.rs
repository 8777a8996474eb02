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

/// The paper's shortcut, as we reconstruct it (the paper gives no
/// coefficients): cos^k ψ replaced by the even quartic a0 + a2 ψ² + a4 ψ⁴
/// fitted by least squares on |ψ| ≤ ψc, where cos^k ψc = 10⁻³, and zero
/// beyond; its integral is the 5th-degree odd polynomial
/// a0 ψ + a2 ψ³/3 + a4 ψ⁵/5, clamped at ±ψc.
pub fn paper_polynomial_integral(k: f64, lo: f64, hi: f64) -> f64 {
    let psi_c = if k > 0.0 {
        (1e-3f64.powf(1.0 / k)).acos().min(PI / 2.0)
    } else {
        PI / 2.0
    };
    // Normal equations of the fit on a fine grid (Gram matrix of 1, ψ², ψ⁴).
    let n = 400;
    let (mut g, mut r) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
    for i in 0..n {
        let x = psi_c * (i as f64 + 0.5) / n as f64;
        let basis = [1.0, x * x, x.powi(4)];
        let y = x.cos().powf(k);
        for a in 0..3 {
            r[a] += basis[a] * y;
            for b in 0..3 {
                g[a][b] += basis[a] * basis[b];
            }
        }
    }
    let c = solve3(g, r);
    let antiderivative = |x: f64| {
        let x = x.clamp(-psi_c, psi_c);
        c[0] * x + c[1] * x.powi(3) / 3.0 + c[2] * x.powi(5) / 5.0
    };
    if hi <= lo {
        return 0.0;
    }
    antiderivative(hi) - antiderivative(lo)
}

/// Gaussian elimination for a 3 × 3 system.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let pivot = (col..3)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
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

    /// The sweep of the φ-integral accuracy test, for the cos^k lobe: our
    /// closed form and the paper's 5th-degree polynomial against composite
    /// Simpson. Exponents k = 2/α² − 2 (the Blinn lobe as wide as GGX at α)
    /// for α over 0.05–1, turning angles 10°–170°, and lobe peaks inside,
    /// at and beyond the sweep's ends, wherever the range holds at least
    /// 0.1% of the lobe. Prints both, and holds the closed form to 1e-9
    /// (run with `--nocapture` to see the table).
    #[test]
    fn paper_polynomial_sweep() {
        let mut rows = Vec::new();
        let (mut worst_ours, mut worst_paper) = (0.0f64, 0.0f64);
        for alpha in [0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0] {
            let k: f64 = 2.0 / (alpha * alpha) - 2.0;
            let (mut ours_max, mut paper_max, mut paper_sum, mut count) = (0.0f64, 0.0f64, 0.0, 0);
            for turn_deg in [10.0, 30.0, 60.0, 90.0, 120.0, 150.0, 170.0] {
                let theta = f64::to_radians(turn_deg);
                for frac in [-0.3, 0.0, 0.25, 0.5, 0.8, 1.0, 1.4] {
                    // The lobe peak φ_H at frac × θ; the integral runs over
                    // [0 − φ_H, θ − φ_H].
                    let peak = frac * theta;
                    let (lo, hi) = (-peak, theta - peak);
                    let f = |t: f64| t.cos().max(0.0).powf(k);
                    let (a, b) = (lo.max(-PI / 2.0), hi.min(PI / 2.0));
                    if b <= a {
                        continue;
                    }
                    let reference = simpson(f, a, b, 200_000);
                    // Cases that matter: at least 0.1% of the whole lobe
                    // (in the far tails both sides are rounding noise).
                    if reference < 1e-3 * cos_power_integral(k, -PI / 2.0, PI / 2.0) {
                        continue;
                    }
                    let ours = (cos_power_integral(k, lo, hi) - reference).abs() / reference;
                    let paper =
                        (paper_polynomial_integral(k, lo, hi) - reference).abs() / reference;
                    ours_max = ours_max.max(ours);
                    paper_max = paper_max.max(paper);
                    paper_sum += paper;
                    count += 1;
                }
            }
            worst_ours = worst_ours.max(ours_max);
            worst_paper = worst_paper.max(paper_max);
            rows.push(format!(
                "  α {alpha:4.2} (k {k:8.1}): closed form max {ours_max:9.2e} | paper's polynomial max {paper_max:9.2e}, mean {:9.2e}",
                paper_sum / count as f64
            ));
        }
        eprintln!(
            "\nφ-integral of cos^k over the sweep, relative error against Simpson:\n{}\n  worst: closed form {worst_ours:.2e}, polynomial {worst_paper:.2e}",
            rows.join("\n")
        );
        assert!(worst_ours < 1e-9, "closed form {worst_ours}");
        assert!(
            worst_paper > 100.0 * worst_ours,
            "the polynomial is the rougher one"
        );
    }
}
