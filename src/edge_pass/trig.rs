//! sin and cos of one angle together, and the angle of a vector, for the
//! fillet's normal N(φ) = cos φ U + sin φ W, which the φ-integral
//! evaluates at every quadrature node (two or three times per node), and
//! for the angles of the light, view and half vectors about each edge.
//! The C library's `sincos` handles every argument and rounding mode and
//! costs about 110 instructions, its `atan2` about 260 (measured with
//! callgrind in the edge pass); the fillet's angles are a few radians at
//! most.
//!
//! Method (fdlibm's, Sun Microsystems 1993): reduce x = k π/2 + r with
//! |r| ≤ π/4 by Cody–Waite's two-part π/2 (the first part has 33 bits, so
//! k · part is exact for |k| < 2²⁰), then the minimax polynomials of
//! `__kernel_sin` and `__kernel_cos` on [−π/4, π/4] (errors under 2⁻⁵⁸
//! relative), and the quadrant's signs and swap. Arguments beyond 2¹⁹ π/2
//! go to the library. Angles near a known one ([`Near`]) skip the
//! reduction: the kernels of the difference, rotated. The arc tangent is
//! fdlibm's `s_atan.c` and `e_atan2.c` (errors under 1 unit in the last
//! place).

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

/// (sin r, cos r) for |r| ≤ π/4: the kernel polynomials alone.
#[inline]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let sin_poly = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let sin_r = r + r * z * sin_poly;
    let cos_poly = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    // 1 − z/2 + z² p, summed as fdlibm does for |r| ≤ π/4: w = 1 − z/2,
    // then the rounding of w put back.
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + z * z * cos_poly);
    (sin_r, cos_r)
}

/// (sin x, cos x), within 2 units in the last place of the library's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let k = (x * TWO_OVER_PI).round();
    if k.is_nan() || k.abs() >= (1 << 19) as f64 {
        return x.sin_cos(); // huge or not finite
    }
    let r = (x - k * PIO2_HEAD) - k * PIO2_TAIL;
    let (sin_r, cos_r) = kernel(r);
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

/// sin and cos of angles near a centre c, as the nodes of one quadrature
/// piece are: sin(c + d) = sin c cos d + cos c sin d and
/// cos(c + d) = cos c cos d − sin c sin d, with (sin d, cos d) from the
/// kernels for |d| ≤ π/4 (no reduction, no quadrant), and from
/// [`sin_cos`] of the angle itself beyond.
#[derive(Clone, Copy, Debug)]
pub struct Near {
    centre: f64,
    sin: f64,
    cos: f64,
}

impl Near {
    pub fn new(centre: f64) -> Near {
        let (sin, cos) = sin_cos(centre);
        Near { centre, sin, cos }
    }

    /// (sin x, cos x), within 3 units in the last place of the library's.
    #[inline]
    pub fn at(&self, x: f64) -> (f64, f64) {
        let d = x - self.centre;
        if d.abs() > std::f64::consts::FRAC_PI_4 || d.is_nan() {
            return sin_cos(x);
        }
        self.turned(kernel(d))
    }

    /// The centre's (sin, cos) turned by an angle d given as (sin d, cos d).
    #[inline]
    fn turned(&self, (sin_d, cos_d): (f64, f64)) -> (f64, f64) {
        (
            self.sin * cos_d + self.cos * sin_d,
            self.cos * cos_d - self.sin * sin_d,
        )
    }

    /// [`Near::at`] at four angles: (sines, cosines), the same values to
    /// the bit, as lane loops that a compiler can vectorise.
    #[inline]
    pub fn at4(&self, x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
        let mut d = [0.0; 4];
        let mut near = true;
        for k in 0..4 {
            d[k] = x[k] - self.centre;
            // (A NaN fails the comparison and takes the plain path, as in
            // `at`.)
            near &= d[k].abs() <= std::f64::consts::FRAC_PI_4;
        }
        let (mut sin, mut cos) = ([0.0; 4], [0.0; 4]);
        if !near {
            for k in 0..4 {
                (sin[k], cos[k]) = self.at(x[k]);
            }
            return (sin, cos);
        }
        for k in 0..4 {
            (sin[k], cos[k]) = self.turned(kernel(d[k]));
        }
        (sin, cos)
    }
}

/// atan(x) ≈ x − x³ (T0 + x² T1 + … + x²⁰ T10) on |x| ≤ 7/16, split in odd
/// and even powers of x⁴ (fdlibm's aT).
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-1,
    -1.999_999_999_987_648_324_76e-1,
    1.428_571_427_250_346_637_11e-1,
    -1.111_111_040_546_235_578_80e-1,
    9.090_887_133_436_506_561_96e-2,
    -7.691_876_205_044_829_994_95e-2,
    6.661_073_137_387_531_206_69e-2,
    -5.833_570_133_790_573_486_45e-2,
    4.976_877_994_615_932_360_17e-2,
    -3.653_157_274_421_691_552_70e-2,
    1.628_582_011_536_578_236_23e-2,
];
/// atan(0.5), atan(1), atan(1.5), atan(∞) as head and tail (atanhi,
/// atanlo; the heads of π/4 and π/2 are the f64 constants).
const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-1,
    std::f64::consts::FRAC_PI_4,
    9.827_937_232_473_290_540_82e-1,
    std::f64::consts::FRAC_PI_2,
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
/// π's tail beyond its f64 (fdlibm's pi_lo).
const PI_LO: f64 = 1.224_646_799_147_353_207_2e-16;

/// atan(x) for x ≥ 0 (fdlibm's s_atan.c): reduced to |t| ≤ 7/16 about
/// 0, 0.5, 1, 1.5 or ∞ by atan x = atan c + atan((x − c)/(1 + c x)).
fn atan_nonnegative(x: f64) -> f64 {
    let (id, t) = if x < 0.4375 {
        if x < 1e-8 {
            return x;
        }
        (None, x)
    } else if x < 0.6875 {
        (Some(0), (2.0 * x - 1.0) / (2.0 + x))
    } else if x < 1.1875 {
        (Some(1), (x - 1.0) / (x + 1.0))
    } else if x < 2.4375 {
        (Some(2), (x - 1.5) / (1.0 + 1.5 * x))
    } else if x < 1.8e16 {
        (Some(3), -1.0 / x)
    } else {
        return ATAN_HI[3] + ATAN_LO[3];
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => t - t * (s1 + s2),
        Some(i) => ATAN_HI[i] - ((t * (s1 + s2) - ATAN_LO[i]) - t),
    }
}

/// The angle of (x, y) from the x axis, in [−π, π]: `y.atan2(x)`, within
/// one unit in the last place of the library's (fdlibm's e_atan2.c).
/// Zeros, infinities and NaNs go to the library.
pub fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    if !(x.is_finite() && y.is_finite()) || x == 0.0 || y == 0.0 {
        return y.atan2(x);
    }
    let ratio = (y / x).abs();
    // atan |y/x|, 0 where x < 0 and |y/x| underflows below 2⁻⁶⁰ (fdlibm).
    let z = if ratio > 1.152_921_504_606_846_976e18 {
        FRAC_PI_2 + 0.5 * PI_LO
    } else if x < 0.0 && ratio < 8.673_617_379_884_035_472e-19 {
        0.0
    } else {
        atan_nonnegative(ratio)
    };
    match (x < 0.0, y < 0.0) {
        (false, false) => z,
        (false, true) => -z,
        (true, false) => PI - (z - PI_LO),
        (true, true) => (z - PI_LO) - PI,
    }
}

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

    /// Angles near a centre against the C library: centres over ±6 rad,
    /// every offset to ±1 rad (past π/4 the plain path), within 3.4e-16
    /// absolute (three units in the last place of a value near 1).
    #[test]
    fn near_matches_the_library() {
        let mut worst = 0.0f64;
        for i in 0..=600 {
            let centre = -6.0 + 12.0 * i as f64 / 600.0;
            let near = Near::new(centre);
            for j in 0..=400 {
                let x = centre - 1.0 + 2.0 * j as f64 / 400.0;
                let (s, c) = near.at(x);
                worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            }
        }
        eprintln!("Near: worst absolute error {worst:e}");
        assert!(worst <= 3.4e-16, "worst absolute error {worst:e}");
        assert!(Near::new(0.3).at(f64::NAN).0.is_nan());
    }

    /// The arc tangent against the C library, over every direction of the
    /// plane at lengths from 1e-300 to 1e300, the axes, and ratios by every
    /// interval of the reduction: within one unit in the last place of the
    /// library's result; zeros, infinities and NaNs exactly as the
    /// library's.
    #[test]
    fn atan2_matches_the_library() {
        let mut worst_ulps = 0.0f64;
        let mut check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            if want.is_nan() {
                assert!(got.is_nan(), "atan2({y}, {x}) = {got}");
                return;
            }
            let ulp = want.abs().next_up() - want.abs();
            worst_ulps = worst_ulps.max((got - want).abs() / ulp);
        };
        let n = 200_000;
        for i in 0..n {
            let a = -std::f64::consts::PI + std::f64::consts::TAU * (i as f64 + 0.37) / n as f64;
            for len in [1e-300, 1e-8, 1.0, 3.7, 1e12, 1e300] {
                check(len * a.sin(), len * a.cos());
            }
        }
        for r in [
            0.0, 1e-20, 1e-9, 0.3, 0.4375, 0.5, 0.6875, 1.0, 1.1875, 1.5, 2.4375, 7.0, 1e17, 1e19,
        ] {
            for (sy, sx) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                check(sy * r, sx * 1.0);
                check(sy * 1.0, sx * r);
            }
        }
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (f64::INFINITY, 2.0),
            (2.0, f64::NEG_INFINITY),
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
        ] {
            let (got, want) = (atan2(y, x), y.atan2(x));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "atan2({y}, {x}) = {got}, library {want}"
            );
        }
        eprintln!("atan2: worst error {worst_ulps:.2} units in the last place");
        assert!(worst_ulps <= 1.0, "worst error {worst_ulps} ulp");
    }

    /// Four angles at once are the four one at a time, to the bit, near
    /// and past π/4 from the centre.
    #[test]
    fn near_four_at_once_is_near_one_at_a_time() {
        for centre in [-2.0, 0.0, 0.7, 3.1] {
            let near = Near::new(centre);
            for spread in [0.01, 0.3, 0.78, 0.9] {
                let x = [-1.0, -0.3, 0.5, 1.0].map(|f| centre + f * spread);
                let (s4, c4) = near.at4(x);
                for k in 0..4 {
                    let (s, c) = near.at(x[k]);
                    assert_eq!(
                        (s4[k].to_bits(), c4[k].to_bits()),
                        (s.to_bits(), c.to_bits())
                    );
                }
            }
        }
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
