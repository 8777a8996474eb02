//! Where across a fillet a light reaches: a shadow boundary may cross the
//! fillet's cross-section, and then only part of the section is lit.
//!
//! A section is r wide, so a shadow boundary across it is one of the
//! light's own shadow edges seen within r: the edge of an occluder that
//! the fillet's face-facing part sees past and its other part does not.
//! On a pocket's floor cove lit low over the pocket's front rim, the
//! rim's shadow crosses the cove near its wall side. The highlight's peak
//! sits in the shadow and its tail beyond does not: a single shadow ray
//! from the peak darkened the whole section, where Cycles renders the
//! tail (the cove's band flux was 0.1% of Cycles' for that light).
//!
//! So the section is probed at its two ends (inset by 1/32 of its width,
//! where N·L or N·V reaches 0) and at the lobe's peak. Where two adjacent
//! probes disagree, the boundary between them is found by bisection to
//! 2^−10 of their distance. The lit part is then at most two ranges: lit,
//! shadowed, lit (an occluder whose shadow falls on the peak only), or a
//! single range. A shadow narrower than the probes' spacing that no probe
//! meets is missed; it would be narrower than half the fillet.

/// Bisection steps between two disagreeing probes.
const BISECTIONS: usize = 10;

/// The section's ends are probed this fraction of its width inside it.
const END_INSET: f64 = 1.0 / 32.0;

/// The lit part of a section: up to two ranges of the normal angle φ,
/// in increasing order, within the section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LitRanges {
    ranges: [[f64; 2]; 2],
    count: usize,
    peak_lit: bool,
}

impl LitRanges {
    /// The ranges.
    pub fn ranges(&self) -> &[[f64; 2]] {
        &self.ranges[..self.count]
    }

    /// Whether the light reaches the lobe's peak (clamped into the
    /// section).
    pub fn peak_lit(&self) -> bool {
        self.peak_lit
    }

    /// Whether no part of the section is lit.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    fn push(&mut self, lo: f64, hi: f64) {
        if hi > lo {
            self.ranges[self.count] = [lo, hi];
            self.count += 1;
        }
    }
}

/// The lit part of the section [a, b] (a < b) whose lobe peaks at `peak`,
/// where `reaches(φ)` tells whether the light reaches the fillet point at
/// normal angle φ.
pub fn lit_ranges(a: f64, b: f64, peak: f64, mut reaches: impl FnMut(f64) -> bool) -> LitRanges {
    let mut out = LitRanges::default();
    if b <= a {
        return out;
    }
    let inset = END_INSET * (b - a);
    let probes = [a + inset, peak.clamp(a + inset, b - inset), b - inset];
    let lit = [reaches(probes[0]), reaches(probes[1]), reaches(probes[2])];
    out.peak_lit = lit[1];
    if lit[0] == lit[1] && lit[1] == lit[2] {
        if lit[0] {
            out.push(a, b);
        }
        return out;
    }
    // The boundary between probes i and i + 1 (they disagree).
    let mut boundary = |i: usize| {
        let (mut lo, mut hi) = (probes[i], probes[i + 1]);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if reaches(mid) == lit[i] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    match lit {
        [true, true, false] => out.push(a, boundary(1)),
        [false, true, true] => out.push(boundary(0), b),
        [true, false, false] => out.push(a, boundary(0)),
        [false, false, true] => out.push(boundary(1), b),
        [false, true, false] => {
            let lo = boundary(0);
            out.push(lo, boundary(1));
        }
        [true, false, true] => {
            let first = boundary(0);
            let second = boundary(1);
            out.push(a, first);
            out.push(second, b);
        }
        _ => unreachable!("the probes disagree"),
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pattern of a shadow over the section: none, all, one side,
    /// the middle, both sides; the boundaries found to the bisection's
    /// precision, 2^−10 of the probes' spacing.
    #[test]
    fn finds_each_shadow_boundary() {
        let (a, b) = (0.0, 1.6);
        let tol = (b - a) / 1024.0;
        let check = |got: LitRanges, want: &[[f64; 2]]| {
            assert_eq!(got.ranges().len(), want.len(), "{got:?} against {want:?}");
            for (g, w) in got.ranges().iter().zip(want) {
                assert!((g[0] - w[0]).abs() <= tol && (g[1] - w[1]).abs() <= tol);
            }
        };
        check(lit_ranges(a, b, 0.8, |_| true), &[[a, b]]);
        check(lit_ranges(a, b, 0.8, |_| false), &[]);
        check(lit_ranges(a, b, 0.5, |p| p > 1.1), &[[1.1, b]]);
        check(lit_ranges(a, b, 0.5, |p| p < 1.1), &[[a, 1.1]]);
        check(lit_ranges(a, b, 0.5, |p| p < 0.3), &[[a, 0.3]]);
        check(
            lit_ranges(a, b, 0.8, |p| (0.4..1.3).contains(&p)),
            &[[0.4, 1.3]],
        );
        check(
            lit_ranges(a, b, 0.8, |p| !(0.6..=1.0).contains(&p)),
            &[[a, 0.6], [1.0, b]],
        );
        // A peak outside the section is probed at the nearer end.
        check(lit_ranges(a, b, 5.0, |p| p > 0.9), &[[0.9, b]]);
        // An empty section has no lit part.
        assert!(lit_ranges(b, a, 0.8, |_| true).is_empty());
    }
}
