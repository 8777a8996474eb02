//! sin and cos of one angle together, for the fillet's normal
//! N(φ) = cos φ U + sin φ W, which the φ-integral evaluates at every
//! quadrature node (two or three times per node). The C library's
//! `sincos` handles every argument and rounding mode and costs about
//! 110 instructions; the fillet's angles are a few radians at most.
//!
//! Method (fdlibm's, Sun Microsystems 1993): reduce x = k π/2 + r with
//! |r| ≤ π/4 by Cody–Waite's two-part π/2 (the first part has 33 bits, so
//! k · part is exact for |k| < 2²⁰), then the minimax polynomials of
//! `__kernel_sin` and `__kernel_cos` on [−π/4, π/4] (errors under 2⁻⁵⁸
//! relative), and the quadrant's signs and swap. Arguments beyond 2¹⁹ π/2
//! go to the library.

// The constants as fdlibm publishes them (they round to the same f64).
#![allow(clippy::excessive_precision)]

/// π/2 as a 33-bit head and its tail (fdlibm's pio2_1, pio2_1t).
const PIO2_HEAD: f64 = 1.570_796_326_734_125_614_17;
const PIO2_TAIL: f64 = 6.077_100_506_506_192_249_32e-11;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

/// sin r ≈ r + r³ (S1 + r² (S2 + … + r² S6)) on [−π/4, π/4].
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
/// cos r ≈ 1 − r²/2 + r⁴ (C1 + r² (C2 + … + r² C6)) on [−π/4, π/4].
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// (sin x, cos x), within 2 units in the last place of the library's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let k = (x * TWO_OVER_PI).round();
    if k.is_nan() || k.abs() >= (1 << 19) as f64 {
        return x.sin_cos(); // huge or not finite
    }
    let r = (x - k * PIO2_HEAD) - k * PIO2_TAIL;
    let z = r * r;
    let sin_poly = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let sin_r = r + r * z * sin_poly;
    let cos_poly = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    // 1 − z/2 + z² p, summed as fdlibm does for |r| ≤ π/4: w = 1 − z/2,
    // then the rounding of w put back.
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + z * z * cos_poly);
    match (k as i64).rem_euclid(4) {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    }
}

/// (sin, cos) of start + k · step for k = 0, 1, 2, …: each from the one
/// before by the rotation through `step` (sin(x + h) = sin x cos h +
/// cos x sin h, cos(x + h) = cos x cos h − sin x sin h), taken afresh from
/// [`sin_cos`] every 16 steps (`RESTART`) so that rounding cannot build up
/// (within 1.4e-15 of the library's: the rounding of up to 15 rotations).
pub fn sin_cos_steps(start: f64, step: f64) -> impl Iterator<Item = (f64, f64)> {
    let (sin_h, cos_h) = sin_cos(step);
    let mut current = (0.0, 0.0);
    (0usize..).map(move |k| {
        current = if k % RESTART == 0 {
            sin_cos(start + k as f64 * step)
        } else {
            let (sin, cos) = current;
            (sin * cos_h + cos * sin_h, cos * cos_h - sin * sin_h)
        };
        current
    })
}

/// Steps of [`sin_cos_steps`] between fresh values.
const RESTART: usize = 16;

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the C library over ±40 rad (every quadrant, many turns,
    /// and the small angles near 0): absolute error at most 2.3e-16, two
    /// units in the last place of a value near 1.
    #[test]
    fn sin_cos_matches_the_library() {
        let mut worst = 0.0f64;
        let n = 400_000;
        for i in 0..=n {
            let x = -40.0 + 80.0 * i as f64 / n as f64;
            for x in [x, x * 1e-3, x * 1e-9] {
                let (s, c) = sin_cos(x);
                worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            }
        }
        // Quadrant boundaries exactly.
        for k in -40..=40 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        eprintln!("sin_cos: worst absolute error {worst:e}");
        assert!(worst <= 2.3e-16, "worst absolute error {worst:e}");
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert_eq!(sin_cos(1e300), 1e300f64.sin_cos());
    }

    /// The rotated steps against the C library: every step size and start
    /// a fillet sweep uses (sweeps up to π cut into up to 1024 half
    /// cells), within 2e-15 (measured 1.3e-15).
    #[test]
    fn sin_cos_steps_match_the_library() {
        let mut worst = 0.0f64;
        for start in [-3.0, -1.2, 0.0, 0.4, 2.9] {
            for n in [1usize, 3, 16, 17, 100, 1024] {
                let step = std::f64::consts::PI / n as f64;
                for (k, (s, c)) in sin_cos_steps(start, step).take(n + 1).enumerate() {
                    let x = start + k as f64 * step;
                    worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
                }
            }
        }
        eprintln!("sin_cos_steps: worst absolute error {worst:e}");
        assert!(worst <= 2e-15, "worst absolute error {worst:e}");
    }
}
