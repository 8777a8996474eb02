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
//! where N·L or N·V reaches 0) and at the lobe's peak (`PROBES` of
//! them; more would go evenly between the ends). Where two adjacent
//! probes disagree, the boundary between them is found by bisection to
//! 2^−10 of their distance, and opens or closes a lit range. With three
//! probes the lit part is at most two ranges: lit, shadowed, lit (an
//! occluder whose shadow falls on the peak only), or a single range. A
//! shadow narrower than the probes' spacing that no probe meets is
//! missed; it would be narrower than half the fillet.

/// Probes across a section: its two ends and the lobe's peak, and, past
/// three, evenly between the ends. Five and nine give the same figures
/// to 0.3% in flux and 0.1% in RMSE on
/// `shadow_boundaries_on_a_fillet_match_a_brute_force_integral`'s parts.
/// Probing the ends only where the peak is in shadow halves the extra
/// shadow rays on the 200k-edge assembly (937k → 557k, against 248k
/// with the peak alone) and changes neither test part, but takes back
/// spot_dielectric's gain against Cycles (composite RMSE 0.0083 → 0.0069
/// with both ends probed, 0.0082 without): a lit peak's shadowed tail
/// counts there.
const PROBES: usize = 3;

/// Most lit ranges a section can have: one more than half the probes'
/// gaps.
const MAX_RANGES: usize = PROBES / 2 + 1;

/// Bisection steps between two disagreeing probes.
const BISECTIONS: usize = 10;

/// The section's ends are probed this fraction of its width inside it.
const END_INSET: f64 = 1.0 / 32.0;

/// The lit part of a section: up to `MAX_RANGES` ranges of the normal angle φ,
/// in increasing order, within the section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LitRanges {
    ranges: [[f64; 2]; MAX_RANGES],
    count: usize,
    peak_lit: bool,
    /// The section [a, b] probed.
    section: [f64; 2],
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

    /// How far the lit part moved from `other`'s, of the same fillet
    /// elsewhere along its edge: the measure (in φ) of the normal angles
    /// lit in one and not the other, within the part of the section both
    /// share. A shadow boundary that moves across the section by δ
    /// counts δ; one that enters it from an end, how far in it reaches.
    /// Where no shadow falls, or the whole section is dark in both, it
    /// is 0, however the section's facing limits move.
    pub fn moved_from(&self, other: &LitRanges) -> f64 {
        let lo = self.section[0].max(other.section[0]);
        let hi = self.section[1].min(other.section[1]);
        if hi <= lo {
            return 0.0;
        }
        let within = |r: &[f64; 2]| (r[0].max(lo), r[1].min(hi));
        let length = |x: &LitRanges| {
            x.ranges()
                .iter()
                .map(|r| {
                    let (a, b) = within(r);
                    (b - a).max(0.0)
                })
                .sum::<f64>()
        };
        let mut both = 0.0;
        for p in self.ranges() {
            for q in other.ranges() {
                let (a, b) = within(p);
                let (c, d) = within(q);
                both += (b.min(d) - a.max(c)).max(0.0);
            }
        }
        length(self) + length(other) - 2.0 * both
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
pub fn lit_ranges(a: f64, b: f64, peak: f64, reaches: impl FnMut(f64) -> bool) -> LitRanges {
    lit_ranges_to(a, b, peak, BISECTIONS, reaches)
}

/// Whether the light reaches any of the section and its peak, from the
/// probes alone (no bisection): [`lit_ranges`]' `is_empty` and `peak_lit`
/// for a third of its shadow rays or fewer.
pub fn probe_reach(a: f64, b: f64, peak: f64, reaches: impl FnMut(f64) -> bool) -> LitRanges {
    lit_ranges_to(a, b, peak, 0, reaches)
}

/// [`lit_ranges`] with each boundary bisected `bisections` times (with
/// none, it lies halfway between its probes).
fn lit_ranges_to(
    a: f64,
    b: f64,
    peak: f64,
    bisections: usize,
    mut reaches: impl FnMut(f64) -> bool,
) -> LitRanges {
    let mut out = LitRanges {
        section: [a, b],
        ..LitRanges::default()
    };
    if b <= a {
        return out;
    }
    let inset = END_INSET * (b - a);
    let (lo, hi) = (a + inset, b - inset);
    // The ends, the peak, and between them evenly (in order).
    let peak = peak.clamp(lo, hi);
    let mut probes = [0.0; PROBES];
    for (k, p) in probes.iter_mut().enumerate() {
        *p = lo + (hi - lo) * k as f64 / (PROBES - 2) as f64;
    }
    probes[PROBES - 1] = peak;
    probes.sort_by(f64::total_cmp);
    let mut lit = [false; PROBES];
    for (l, &p) in lit.iter_mut().zip(&probes) {
        *l = reaches(p);
        if p == peak {
            out.peak_lit = *l;
        }
    }
    // Walk the probes: each disagreeing pair's boundary, by bisection,
    // opens or closes a lit range (a lit first probe opens one at a).
    let mut open = lit[0].then_some(a);
    for i in 0..PROBES - 1 {
        if lit[i] == lit[i + 1] {
            continue;
        }
        let (mut l, mut h) = (probes[i], probes[i + 1]);
        for _ in 0..bisections {
            let mid = 0.5 * (l + h);
            if reaches(mid) == lit[i] {
                l = mid;
            } else {
                h = mid;
            }
        }
        let at = 0.5 * (l + h);
        match open.take() {
            Some(from) => out.push(from, at),
            None => open = Some(at),
        }
    }
    if let Some(from) = open {
        out.push(from, b);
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
        // The probes alone tell whether any of it is lit, and its peak.
        for (peak, reaches) in [(0.5, 1.1), (0.5, 0.3), (1.2, 0.3)] {
            let shadowed_beyond = |p: f64| p < reaches;
            let (full, quick) = (
                lit_ranges(a, b, peak, shadowed_beyond),
                probe_reach(a, b, peak, shadowed_beyond),
            );
            assert_eq!(
                (full.is_empty(), full.peak_lit()),
                (quick.is_empty(), quick.peak_lit())
            );
        }
        // A peak outside the section is probed at the nearer end.
        check(lit_ranges(a, b, 5.0, |p| p > 0.9), &[[0.9, b]]);
        // An empty section has no lit part.
        assert!(lit_ranges(b, a, 0.8, |_| true).is_empty());
    }

    /// How far the lit part moved, against the ranges' own arithmetic: a
    /// boundary's shift, a shadow entering from an end, and none where
    /// only the section's facing limits move (to the bisection's
    /// precision, one 2^−10 step of the probes' spacing per boundary).
    #[test]
    fn measures_how_far_the_lit_part_moved() {
        let tol = 2.0 * 1.6 / 1024.0;
        let near = |got: f64, want: f64| assert!((got - want).abs() <= tol, "{got} against {want}");
        let all = lit_ranges(0.0, 1.6, 0.8, |_| true);
        let narrower = lit_ranges(0.2, 1.5, 0.8, |_| true);
        near(all.moved_from(&narrower), 0.0);
        let dark = lit_ranges(0.0, 1.6, 0.8, |_| false);
        near(dark.moved_from(&lit_ranges(0.1, 1.6, 0.8, |_| false)), 0.0);
        let wall_side = |at: f64| lit_ranges(0.0, 1.6, 0.5, move |p| p > at);
        near(wall_side(1.1).moved_from(&wall_side(0.9)), 0.2);
        near(wall_side(0.9).moved_from(&wall_side(1.1)), 0.2);
        near(all.moved_from(&wall_side(0.4)), 0.4);
        // Both boundaries of a shadow over the middle.
        let middle = |lo: f64, hi: f64| lit_ranges(0.0, 1.6, 0.8, move |p| !(lo..=hi).contains(&p));
        near(middle(0.6, 1.0).moved_from(&middle(0.5, 1.2)), 0.3);
        near(dark.moved_from(&all), 1.6);
    }
}
