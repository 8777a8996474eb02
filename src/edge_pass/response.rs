//! The fillet's response to one light, integrated over its normal angle:
//!
//!   Q = ∫ f(L, V; N(φ)) (N·L)(N·V) dφ        (per colour channel)
//!
//! over the part of each φ-slice that faces both the light and the viewer,
//! with f the same BSDF as the face pass (Principled: GGX with G2,
//! multiscatter compensation and Fresnel inside the integral, plus the
//! layered Lambert diffuse; or the paper's cos^k lobe). A point light of
//! intensity I at distance d then gives the flux per pixel of line length
//! S_e = (I r / d²) K Q, K the projection factor (physics notes §2).
//!
//! Quadrature: Gauss–Legendre on pieces cut at the lobe's peak φ_H and at
//! φ_H ± w·4^k (w = α/|H⊥| the lobe's width), and at geometric steps from
//! the ends of the visible range; each piece's order comes from its
//! distance to the integrand's singularities. No cuts are needed where N·V
//! crosses the albedo table's nodes, because the BSDF reads that table
//! through a C² spline (`shade::principled`); the Fresnel factor's table,
//! read linearly, weighs only the diffuse part. Slice bounds are not cuts:
//! a piece that they cross is split by integrating its interpolating
//! polynomial at the rule's nodes (a Legendre series). For the cos^k lobe
//! the specular part is the closed form of [`super::blinn`].

use std::f64::consts::PI;
use std::sync::OnceLock;

use glam::DVec3;

use super::blinn::cos_power_integral;
use super::cosines::{Cosines, SweepCosines};
use super::integral::{visible_range, Sweep};
use super::trig::Near;
use crate::shade::ggx;
use crate::shade::principled::{Model, Prepared};

/// Most Gauss–Legendre nodes on one piece.
const MAX_NODES: usize = 16;
/// The error each piece's rule is chosen for, relative to the integrand's
/// scale there: the sweep, its slices and their moments then meet 1e-5
/// with a margin of 3 or more (`sweep_matches_adaptive_quadrature`,
/// `each_slice_matches_adaptive_quadrature`).
const PIECE_TOLERANCE: f64 = 1e-6;

/// Gauss–Legendre rules of 1..=MAX_NODES nodes on [0, 1].
fn rules() -> &'static [Vec<(f64, f64)>] {
    static RULES: OnceLock<Vec<Vec<(f64, f64)>>> = OnceLock::new();
    RULES.get_or_init(|| (1..=MAX_NODES).map(ggx::gauss_legendre).collect())
}

/// The rule for the piece [lo, hi] of an integrand analytic but for the
/// singularities `poles` (real part, imaginary distance, in φ): the lobe's
/// near peak ± i·width (GGX's D = α²/(π cos⁴θ (α² + tan²θ))², tan θ = ±iα)
/// and Smith's branch points beside the ends of the visible range. An
/// n-node Gauss–Legendre rule converges like ρ^(−2n), where ρ is the sum
/// of the semi-axes of the largest Bernstein ellipse about the piece that
/// excludes every singularity (Trefethen, Approximation Theory and
/// Approximation Practice, ch. 19); the constant grows as the singularity
/// nears the ellipse, so n is chosen for ρ^(−n) ≤ PIECE_TOLERANCE.
/// Pieces far from every singularity, in its own width, need few nodes.
fn nodes_for(lo: f64, hi: f64, poles: &[(f64, f64)]) -> &'static [(f64, f64)] {
    let half = 0.5 * (hi - lo);
    if half <= 0.0 {
        return &rules()[0];
    }
    let centre = 0.5 * (lo + hi);
    let rho = poles
        .iter()
        .map(|&(at, width)| {
            // z = (pole − centre) / half as a complex number. The ellipse
            // with foci ±1 through z has semi-major axis
            // s = (|z − 1| + |z + 1|)/2, and ρ = s + √(s² − 1)
            // (= |z ± √(z² − 1)| on the branch with |·| ≥ 1).
            let (re, im) = ((at - centre) / half, width / half);
            let im2 = im * im;
            let s = 0.5 * (((re - 1.0).powi(2) + im2).sqrt() + ((re + 1.0).powi(2) + im2).sqrt());
            s + (s * s - 1.0).max(0.0).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    // Away from every singularity the integrand still turns with the
    // cosines of the sweep (scale 1 rad): at least as many nodes as that
    // needs.
    let smooth = 2.0 + (8.0 * half).ceil();
    // The least n with ρ^(−n) ≤ PIECE_TOLERANCE, i.e. ρ ≥ tolerance^(−1/n),
    // from 3 nodes up (fewer are never used).
    let thresholds = node_thresholds();
    let n = (3..MAX_NODES)
        .find(|&n| rho >= thresholds[n])
        .unwrap_or(MAX_NODES);
    let n = (n as f64).max(smooth).min(MAX_NODES as f64) as usize;
    &rules()[n - 1]
}

/// PIECE_TOLERANCE^(−1/n) for n = 0..=MAX_NODES (∞ at n = 0): an n-node
/// rule suffices where ρ reaches it.
fn node_thresholds() -> &'static [f64; MAX_NODES + 1] {
    static THRESHOLDS: OnceLock<[f64; MAX_NODES + 1]> = OnceLock::new();
    THRESHOLDS.get_or_init(|| {
        let mut t = [f64::INFINITY; MAX_NODES + 1];
        for (n, tn) in t.iter_mut().enumerate().skip(1) {
            *tn = PIECE_TOLERANCE.powf(-1.0 / n as f64);
        }
        t
    })
}

/// Diffuse (3), specular (3) and the specular moment: what a piece sums.
const QUANTITIES: usize = 7;

/// What a piece sums at a node at angle `phi` with diffuse and specular
/// parts `d` and `s` of the integrand (times N·V): both, and the specular
/// moment φ (s_R + s_G + s_B).
fn quantities(phi: f64, d: [f64; 3], s: [f64; 3]) -> [f64; QUANTITIES] {
    [
        d[0],
        d[1],
        d[2],
        s[0],
        s[1],
        s[2],
        phi * (s[0] + s[1] + s[2]),
    ]
}

/// Partial integrals of the polynomial that interpolates a piece's values
/// at the n nodes of its Gauss–Legendre rule on [0, 1]: with the
/// interpolant as a Legendre series in ξ = 2x − 1,
/// p = Σ_k c_k P_k(ξ), c_k = (2k + 1) Σ_i w_i f_i P_k(ξ_i) (exact for the
/// interpolant, the rule being exact to degree 2n − 1), and
/// ∫_{−1}^{ξ} P_0 = ξ + 1, ∫_{−1}^{ξ} P_k = (P_{k+1} − P_{k−1})/(2k + 1),
/// the integral over [0, x] is Σ_i f_i ω_i(x) with
/// ω_i(x) = Σ_k S_ik J_k(ξ), J_0 = ξ + 1, J_k = P_{k+1} − P_{k−1}, and
/// S_ik = ½ w_i P_k(ξ_i) (the factor 2k + 1 of c_k cancels the 1/(2k + 1)
/// of the antiderivative, except for k = 0 where it is 1).
/// S depends only on the rule, so it is tabulated once per rule.
struct PartialWeights {
    /// S_ik for each rule of n = 1..=MAX_NODES nodes, stored by k then i
    /// (zero past n), so that ω is a sum of whole rows scaled by J_k.
    tables: Vec<[[f64; MAX_NODES]; MAX_NODES]>,
}

impl PartialWeights {
    fn get() -> &'static PartialWeights {
        static WEIGHTS: OnceLock<PartialWeights> = OnceLock::new();
        WEIGHTS.get_or_init(|| PartialWeights {
            tables: rules()
                .iter()
                .map(|rule| {
                    let mut s = [[0.0; MAX_NODES]; MAX_NODES];
                    for (i, &(x, w)) in rule.iter().enumerate() {
                        let p = legendre_values(2.0 * x - 1.0, rule.len());
                        for (k, row) in s.iter_mut().enumerate().take(rule.len()) {
                            row[i] = 0.5 * w * p[k];
                        }
                    }
                    s
                })
                .collect(),
        })
    }

    /// ω_i(to) for the rule of `n` nodes: ∫ p over [0, to] = Σ_i f_i ω_i.
    fn at(&self, n: usize, to: f64) -> [f64; MAX_NODES] {
        let xi = 2.0 * to - 1.0;
        let p = legendre_values(xi, n);
        let mut omega = [0.0; MAX_NODES];
        for (k, row) in self.tables[n - 1].iter().enumerate().take(n) {
            let j = if k == 0 {
                xi + 1.0
            } else {
                p[k + 1] - p[k - 1]
            };
            // Whole rows (zero past n): independent lanes, no chain of sums.
            for (o, s) in omega.iter_mut().zip(row) {
                *o += s * j;
            }
        }
        omega
    }
}

/// Σ_i weight_i · values_i, per quantity.
fn weighted_sum(
    values: &[[f64; QUANTITIES]],
    weights: impl Iterator<Item = f64>,
) -> [f64; QUANTITIES] {
    let mut sum = [0.0; QUANTITIES];
    for (v, weight) in values.iter().zip(weights) {
        for (s, vk) in sum.iter_mut().zip(v) {
            *s += weight * vk;
        }
    }
    sum
}

/// P_0 .. P_n at ξ, by Bonnet's recursion
/// P_{k+1} = ((2k + 1) ξ P_k − k P_{k−1}) / (k + 1), its two coefficients
/// divided out once ([`BONNET`]).
fn legendre_values(xi: f64, n: usize) -> [f64; MAX_NODES + 1] {
    let mut p = [0.0; MAX_NODES + 1];
    p[0] = 1.0;
    if n >= 1 {
        p[1] = xi;
    }
    for k in 1..n {
        let (a, b) = BONNET[k];
        p[k + 1] = a * xi * p[k] - b * p[k - 1];
    }
    p
}

/// ((2k + 1)/(k + 1), k/(k + 1)) for k = 0..MAX_NODES.
const BONNET: [(f64, f64); MAX_NODES + 1] = {
    let mut c = [(0.0, 0.0); MAX_NODES + 1];
    let mut k = 0;
    while k <= MAX_NODES {
        let kf = k as f64;
        c[k] = ((2.0 * kf + 1.0) / (kf + 1.0), kf / (kf + 1.0));
        k += 1;
    }
    c
};

/// A `lit` range that clips nothing: the light reaches the whole sweep.
pub const EVERYWHERE: [f64; 2] = [f64::NEG_INFINITY, f64::INFINITY];

/// Angle and length of X's part across the edge: X·N(φ) = len·cos(φ − angle).
fn across(u: DVec3, w: DVec3, x: DVec3) -> (f64, f64) {
    let (a, b) = (x.dot(u), x.dot(w));
    (super::trig::atan2(b, a), (a * a + b * b).sqrt())
}

/// `angle` moved by whole turns next to `near`.
fn unwrap_near(angle: f64, near: f64) -> f64 {
    angle + (2.0 * PI) * ((near - angle) / (2.0 * PI)).round()
}

/// One slice's response: the specular and diffuse parts of Q, and the
/// first moment ∫ φ |f|(N·L)(N·V) dφ of the specular part (divided by its
/// grey sum, it is where in the slice the highlight sits).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SliceResponse {
    pub specular: [f64; 3],
    pub diffuse: [f64; 3],
    pub moment: f64,
}

impl SliceResponse {
    /// Specular plus diffuse.
    pub fn total(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| self.specular[c] + self.diffuse[c])
    }
}

/// Q for each slice `[bounds[i], bounds[i + 1]]` of the sweep (`u`, `w` the
/// edge frame), for unit `l` (to the light) and `v` (to the viewer).
pub fn slice_responses(
    u: DVec3,
    w: DVec3,
    bounds: &[f64],
    l: DVec3,
    v: DVec3,
    material: &Prepared,
) -> Vec<SliceResponse> {
    let h = (l + v).normalize();
    let mut out = Vec::new();
    slice_responses_along(
        u,
        w,
        bounds,
        l,
        v,
        material,
        None,
        EVERYWHERE,
        &|_, (sin, cos), _| Cosines::of(cos * u + sin * w, l, v, h),
        &mut Vec::new(),
        &mut out,
    );
    out
}

/// [`slice_responses`] with the light and view directions taken at each
/// point of the sweep: `cosines.at(φ, (sin φ, cos φ), (sin ψ, cos ψ))`
/// (or `at4` for four nodes) gives the BSDF's cosines at the fillet point
/// of shading normal N(φ) and
/// geometric normal angle ψ = `geometric.0 + geometric.1 × φ` (ψ = φ
/// where `geometric` is `None`, the faces flat), its own light and view
/// directions there (a light or viewer at distance d turns them by r/d
/// per radian of φ, and near grazing Q changes by about 12× a direction's
/// change, so a fillet some pixels wide needs them point by point). `l`
/// and `v`, the directions at the sweep's middle, place the quadrature's
/// cuts and the visible range; `lit`, the part of the sweep that the
/// light reaches past its occluders (`super::lit`), clips that range.
/// The cos^k lobe's closed form takes `l` and `v` for the whole sweep. The responses go into `out` (one per slice),
/// with `cuts` the quadrature's breakpoints' buffer: both are cleared
/// first, and reused from call to call they spare the allocations.
#[allow(clippy::too_many_arguments)]
pub fn slice_responses_along(
    u: DVec3,
    w: DVec3,
    bounds: &[f64],
    l: DVec3,
    v: DVec3,
    material: &Prepared,
    geometric: Option<(f64, f64)>,
    lit: [f64; 2],
    cosines: &impl SweepCosines,
    cuts: &mut Vec<f64>,
    out: &mut Vec<SliceResponse>,
) {
    let model = material.model();
    out.clear();
    out.resize(bounds.len().saturating_sub(1), SliceResponse::default());
    let (Some(&first), Some(&last)) = (bounds.first(), bounds.last()) else {
        return;
    };
    let sweep = Sweep {
        u,
        w,
        phi: [first, last],
    };
    let Some((a, b)) = visible_range(&sweep, l, v) else {
        return;
    };
    let (a, b) = (a.max(lit[0]), b.min(lit[1]));
    if b <= a {
        return;
    }
    let h = (l + v).normalize();
    let (phi_h, len_h) = across(u, w, h);
    let peak = unwrap_near(phi_h, 0.5 * (a + b));
    let hl = h.dot(l);
    let alpha = material.alpha();
    let width = material.lobe_width(1e-4) / len_h.max(1e-9);
    // Breakpoints over [a, b]: the peak and geometric steps out from it.
    super::integral::peak_cuts_into(cuts, a, b, peak, width);
    // Where N·L and N·V reach 0, at the ends of the half circles about L
    // and V across the sweep: Smith's G1 = 2 N·X / (N·X + √(α² + (1 − α²)
    // (N·X)²)) has branch points at N·X = ±iβ, β = α/√(1 − α²), that is
    // at φ ≈ zero ± iβ/|X⊥|; near N·V = 0 the albedo spline also turns
    // sharpest, within its first node spacing (1/31 in N·V). Geometric
    // steps out from each end of the visible range, starting at its
    // distance to the nearest of these singularities, keep the pieces
    // there short against their distance to it. An end where the sweep
    // stops, far from every zero, needs none.
    let (phi_v, len_v) = across(u, w, v);
    let (phi_l, len_l) = across(u, w, l);
    let mid = 0.5 * (a + b);
    let (centre_v, centre_l) = (unwrap_near(phi_v, mid), unwrap_near(phi_l, mid));
    let beta = (alpha / (1.0 - alpha * alpha).max(1e-6).sqrt()).max(1e-6);
    let node_spacing = 1.0 / (ggx::TABLE_SIZE - 1) as f64;
    let (width_v, width_l) = (
        beta.min(node_spacing) / len_v.max(1e-9),
        beta / len_l.max(1e-9),
    );
    let poles = [
        (peak, width),
        (centre_v - PI / 2.0, width_v),
        (centre_v + PI / 2.0, width_v),
        (centre_l - PI / 2.0, width_l),
        (centre_l + PI / 2.0, width_l),
    ];
    // A peak outside the range is a singularity beyond its nearer end too:
    // the integrand there is all lobe tail, steepest at that end, and the
    // steps out from the peak cross the range only at multiples of the
    // lobe's width. The steps from that end start at half its distance to
    // the peak (the slices' partial integrals, read from each piece's
    // interpolating polynomial, need the pieces there shorter than the
    // whole integral does).
    let beyond = |end: f64| (end == a && peak < a) || (end == b && peak > b);
    for end in [a, b] {
        let to_zero = poles[1..]
            .iter()
            .map(|&(at, im)| (at - end).hypot(im))
            .fold(f64::INFINITY, f64::min);
        let to_peak = if beyond(end) {
            0.5 * (peak - end).hypot(width)
        } else {
            f64::INFINITY
        };
        let mut step = to_zero.min(to_peak);
        while step < b - a {
            for p in [end - step, end + step] {
                if p > a && p < b {
                    cuts.push(p);
                }
            }
            step *= super::integral::STEP_RATIO;
        }
    }
    cuts.sort_unstable_by(f64::total_cmp);
    cuts.dedup();

    let specular_closed_form = matches!(model, Model::Blinn { .. });
    // The nodes' sines and cosines come from the piece's centre, rotated
    // (`Near`), in φ and in the geometric angle ψ.
    let integrand = |phi: f64, near: &Near, near_g: &Near| -> ([f64; 3], [f64; 3]) {
        let shading = near.at(phi);
        let psi = geometric.map_or(shading, |(offset, scale)| near_g.at(offset + scale * phi));
        let c = cosines.at(phi, shading, psi);
        let (nl, nv) = (c.nl, c.nv);
        if nl <= 0.0 || nv <= 0.0 {
            return ([0.0; 3], [0.0; 3]);
        }
        let setup = material.setup(nv);
        // For the cos^k lobe N·H = −1 leaves the diffuse part only; the lobe
        // is added in closed form below.
        let (nh, hl) = if specular_closed_form {
            (-1.0, hl)
        } else {
            (c.nh, c.hl)
        };
        let (d, s) = setup.eval_cos_split(nl, nv, nh, hl);
        (d.map(|x| x * nv), s.map(|x| x * nv))
    };
    // The pieces are cut where the integrand needs it, not at the slices'
    // bounds: a piece that a bound crosses is split by integrating the
    // polynomial that interpolates it at its Gauss–Legendre nodes (its
    // Legendre series), which converges as fast as the rule does.
    let mut slice = 0usize;
    let mut values = [[0.0f64; QUANTITIES]; MAX_NODES];
    for pair in cuts.windows(2) {
        let (lo, hi) = (pair[0], pair[1]);
        let len = hi - lo;
        let rule = nodes_for(lo, hi, &poles);
        let centre = 0.5 * (lo + hi);
        let near = Near::new(centre);
        let near_g = geometric.map_or(near, |(offset, scale)| Near::new(offset + scale * centre));
        // Four nodes at a time where the BSDF allows (the Principled
        // model), the same values as one at a time; the rest one by one.
        let mut batched = 0;
        while !specular_closed_form && batched + 4 <= rule.len() {
            let phi: [f64; 4] = std::array::from_fn(|k| lo + rule[batched + k].0 * len);
            let shading = near.at4(phi);
            let psi = geometric.map_or(shading, |(offset, scale)| {
                near_g.at4(phi.map(|phi| offset + scale * phi))
            });
            let c = cosines.at4(phi, shading, psi);
            let Some((d, s)) = material.eval_cos_split4(c.nl, c.nv, c.nh, c.hl) else {
                break;
            };
            for (k, v) in values[batched..batched + 4].iter_mut().enumerate() {
                let nv = c.nv[k];
                *v = if c.nl[k] <= 0.0 || nv <= 0.0 {
                    [0.0; QUANTITIES]
                } else {
                    let times_nv = |x: [[f64; 4]; 3]| [0, 1, 2].map(|c| x[c][k] * nv);
                    quantities(phi[k], times_nv(d), times_nv(s))
                };
            }
            batched += 4;
        }
        for (v, &(x, _)) in values.iter_mut().zip(rule).skip(batched) {
            let phi = lo + x * len;
            let (d, s) = integrand(phi, &near, &near_g);
            *v = quantities(phi, d, s);
        }
        let values = &values[..rule.len()];
        while slice + 1 < bounds.len() - 1 && lo >= bounds[slice + 1] {
            slice += 1;
        }
        let mut add = |slice: usize, q: [f64; QUANTITIES]| {
            let o = &mut out[slice];
            for c in 0..3 {
                o.diffuse[c] += q[c];
                o.specular[c] += q[3 + c];
            }
            o.moment += q[6];
        };
        // The piece's integral over x in [0, 1]: the rule's sum.
        let whole = weighted_sum(values, rule.iter().map(|&(_, wgt)| wgt));
        if slice + 1 >= bounds.len() - 1 || hi <= bounds[slice + 1] {
            // The whole piece lies in one slice: the rule itself.
            add(slice, whole.map(|q| q * len));
            continue;
        }
        let partial = PartialWeights::get();
        let mut done = [0.0; QUANTITIES];
        while slice + 1 < bounds.len() - 1 && bounds[slice + 1] < hi {
            let omega = partial.at(rule.len(), (bounds[slice + 1] - lo) / len);
            let upto = weighted_sum(values, omega.iter().copied());
            add(
                slice,
                [0, 1, 2, 3, 4, 5, 6].map(|k| (upto[k] - done[k]) * len),
            );
            done = upto;
            slice += 1;
        }
        // The rest of the piece: the rule's own sum (the interpolant's
        // integral over [0, 1]) less what the earlier slices took.
        add(
            slice,
            [0, 1, 2, 3, 4, 5, 6].map(|k| (whole[k] - done[k]) * len),
        );
    }
    if let Model::Blinn { exponent } = model {
        // (k + 2)/(8π) F Σ weights ∫ (|H⊥| cos(φ − φ_H))^k dφ per slice,
        // clipped to |φ − φ_H| < π/2 where N·H > 0.
        let spec = blinn_specular_weights(material, hl);
        for (i, pair) in bounds.windows(2).enumerate() {
            let lo = pair[0].max(a).max(peak - PI / 2.0);
            let hi = pair[1].min(b).min(peak + PI / 2.0);
            if hi <= lo {
                continue;
            }
            let lobe = (exponent + 2.0) / (8.0 * PI)
                * len_h.powf(exponent)
                * cos_power_integral(exponent, lo - peak, hi - peak);
            for c in 0..3 {
                out[i].specular[c] += lobe * spec[c];
            }
            // The moment of the closed form: place it at the lobe's peak
            // clamped into the slice, weighted by the lobe.
            out[i].moment += lobe * (spec[0] + spec[1] + spec[2]) * peak.clamp(lo, hi);
        }
    }
}

/// The Fresnel-weighted specular weight per channel of the cos^k model.
fn blinn_specular_weights(material: &Prepared, hl: f64) -> [f64; 3] {
    use crate::shade::fresnel;
    let m = material.metallic;
    let diel = (1.0 - m) * fresnel::dielectric(hl, material.ior) * material.dielectric;
    material
        .f0_metal
        .map(|c| m * fresnel::schlick(c, hl) + diel)
}

/// ∫ max(N·V, 0) dφ over [lo, hi]: the fillet's projected width per unit
/// r·K, for the coverage layer.
pub fn facing_measure(u: DVec3, w: DVec3, lo: f64, hi: f64, v: DVec3) -> f64 {
    let (phi_v, len_v) = across(u, w, v);
    let c = unwrap_near(phi_v, 0.5 * (lo + hi));
    let (a, b) = (lo.max(c - PI / 2.0), hi.min(c + PI / 2.0));
    if b <= a {
        return 0.0;
    }
    len_v * ((b - c).sin() - (a - c).sin())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shade::ggx::spherical_direction as dir;
    use crate::shade::principled::{Material, Surface, IOR};

    /// The whole sweep, and the sum of its slices, match a fine midpoint rule
    /// of the same integrand, diffuse part included, to 1e-4 relative (the
    /// Fresnel factor's table, read linearly, puts kinks in the diffuse
    /// part that are not cut).
    #[test]
    fn slices_sum_to_a_fine_quadrature() {
        let materials = [
            Material {
                base_color: [0.9, 0.6, 0.3],
                metallic: 1.0,
                roughness: 0.3,
                emission: [0.0; 3],
                surface: Surface::Principled,
                ior: IOR,
            },
            Material {
                base_color: [0.6, 0.05, 0.04],
                metallic: 0.0,
                roughness: 0.25,
                emission: [0.0; 3],
                surface: Surface::Principled,
                ior: IOR,
            },
            Material::cycles_default_surface(),
        ];
        let u = DVec3::Z;
        let w = DVec3::X;
        let theta = PI / 2.0;
        for m in &materials {
            for model in [Model::Principled, Model::Blinn { exponent: 40.0 }] {
                for (l, v) in [
                    (dir(0.5, 0.2), dir(0.9, 0.1)),
                    (dir(1.0, 0.4), dir(0.3, 3.0)),
                    (dir(0.2, 1.0), dir(1.2, 0.0)),
                ] {
                    let bounds: Vec<f64> = (0..=7).map(|i| theta * i as f64 / 7.0).collect();
                    let pm = m.prepare(model);
                    let parts: Vec<[f64; 3]> = slice_responses(u, w, &bounds, l, v, &pm)
                        .iter()
                        .map(SliceResponse::total)
                        .collect();
                    let whole = slice_responses(u, w, &[0.0, theta], l, v, &pm)[0].total();
                    let h = (l + v).normalize();
                    let n = 400_000;
                    let mut fine = [0.0; 3];
                    for k in 0..n {
                        let phi = theta * (k as f64 + 0.5) / n as f64;
                        let nn = phi.cos() * u + phi.sin() * w;
                        let (nl, nv) = (nn.dot(l), nn.dot(v));
                        if nl <= 0.0 || nv <= 0.0 {
                            continue;
                        }
                        let f = m.setup(model, nv).eval_cos(nl, nv, nn.dot(h), h.dot(l));
                        for c in 0..3 {
                            fine[c] += f[c] * nv * theta / n as f64;
                        }
                    }
                    for c in 0..3 {
                        let sum: f64 = parts.iter().map(|p| p[c]).sum();
                        for (what, got) in [("whole", whole[c]), ("slices", sum)] {
                            let rel = (got - fine[c]).abs() / fine[c].abs().max(1e-12);
                            assert!(
                                rel < 1e-4,
                                "{model:?} {what} channel {c}: {got} vs {} ({rel:e})",
                                fine[c]
                            );
                        }
                    }
                }
            }
        }
    }

    /// The quadrature tests' material: a gold-coloured metal of roughness
    /// `rho`, prepared for the Principled model.
    fn gold_metal(rho: f64) -> Prepared {
        Material {
            base_color: [0.9, 0.6, 0.3],
            metallic: 1.0,
            roughness: rho,
            emission: [0.0; 3],
            surface: Surface::Principled,
            ior: IOR,
        }
        .prepare(Model::Principled)
    }

    /// The 36 light/view pairs the quadrature tests sweep, with their
    /// indices.
    fn light_view_pairs() -> impl Iterator<Item = (usize, usize, DVec3, DVec3)> {
        (0..6).flat_map(|i| {
            (0..6).map(move |j| {
                let l = dir(0.3 + 0.45 * i as f64, 0.2 + 1.1 * j as f64);
                let v = dir(1.4 - 0.2 * j as f64, 1.7 + 0.9 * i as f64);
                (i, j, l, v)
            })
        })
    }

    /// The visible range of the sweep (u, w) over [0, turn].
    fn sweep_range(u: DVec3, w: DVec3, turn: f64, l: DVec3, v: DVec3) -> Option<(f64, f64)> {
        let sweep = Sweep {
            u,
            w,
            phi: [0.0, turn],
        };
        visible_range(&sweep, l, v)
    }

    /// The specular part of the sweep's integrand per channel,
    /// f (N·L)(N·V) at N(φ) = cos φ u + sin φ w: what the adaptive
    /// references integrate.
    fn specular_integrand(
        pm: &Prepared,
        u: DVec3,
        w: DVec3,
        l: DVec3,
        v: DVec3,
    ) -> impl Fn(f64) -> [f64; 3] + '_ {
        let h = (l + v).normalize();
        move |phi: f64| {
            let n = phi.cos() * u + phi.sin() * w;
            let (nl, nv) = (n.dot(l), n.dot(v));
            if nl <= 0.0 || nv <= 0.0 {
                return [0.0; 3];
            }
            let (_, s) = pm.setup(nv).eval_cos_split(nl, nv, n.dot(h), h.dot(l));
            s.map(|x| x * nv)
        }
    }

    /// The renderer's sweep integral, with each piece's Gauss–Legendre
    /// order chosen from the lobe's poles, against adaptive Gauss–Kronrod
    /// of the same integrand: over roughness 0.05–1, turning angles
    /// 10°–170° and 36 light/view pairs, split into five slices: within
    /// 1e-5, the φ-integral's required accuracy (measured 6.6e-7). The
    /// worst error is printed, and so is every configuration over 1e-5,
    /// and the mean count of BSDF evaluations per lit sweep.
    #[test]
    fn sweep_matches_adaptive_quadrature() {
        use crate::edge_pass::integral::tests::adaptive;
        let (mut worst, mut checked, mut evaluated) = (0.0f64, 0, 0usize);
        let evaluations = std::cell::Cell::new(0usize);
        for rho in [0.05f64, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0] {
            let pm = gold_metal(rho);
            for turn_deg in [10.0f64, 45.0, 90.0, 135.0, 170.0] {
                let turn = turn_deg.to_radians();
                let (u, w) = (DVec3::X, DVec3::Y);
                for (i, j, l, v) in light_view_pairs() {
                    let bounds: Vec<f64> = (0..=5).map(|k| turn * k as f64 / 5.0).collect();
                    // slice_responses, counting the integrand's evaluations.
                    let h = (l + v).normalize();
                    let counted = |_: f64, (sin, cos): (f64, f64), _| {
                        evaluations.set(evaluations.get() + 1);
                        Cosines::of(cos * u + sin * w, l, v, h)
                    };
                    evaluations.set(0);
                    let mut responses = Vec::new();
                    slice_responses_along(
                        u,
                        w,
                        &bounds,
                        l,
                        v,
                        &pm,
                        None,
                        EVERYWHERE,
                        &counted,
                        &mut Vec::new(),
                        &mut responses,
                    );
                    let fast: f64 = responses.iter().map(|r| r.specular[0]).sum();
                    let Some((a, b)) = sweep_range(u, w, turn, l, v) else {
                        continue;
                    };
                    let spec = specular_integrand(&pm, u, w, l, v);
                    let f = |phi: f64| spec(phi)[0];
                    let reference = adaptive(&f, a, b, 1e-12, 40);
                    if reference > 1e-12 {
                        let e = ((fast - reference) / reference).abs();
                        if e > 1e-5 {
                            eprintln!("rho {rho} turn {turn_deg} i {i} j {j}: {e:e} range {a} {b}");
                        }
                        worst = worst.max(e);
                        checked += 1;
                        evaluated += evaluations.get();
                    }
                }
            }
        }
        assert!(checked > 300, "only {checked} configurations lit");
        eprintln!(
            "sweep integral: worst relative error {worst:e} over {checked} configurations, \
             {:.1} BSDF evaluations per sweep",
            evaluated as f64 / checked as f64
        );
        assert!(worst <= 1e-5, "worst relative error {worst:e}");
    }

    /// Each slice's share, not only their sum: the renderer cuts a sweep
    /// into cells about 0.1 px or 0.1 rad wide (two to a slice), much
    /// narrower than the pieces the integrand needs, and a piece that cell
    /// bounds cross is split by its interpolating polynomial. Against adaptive quadrature of each
    /// slice, over roughness 0.05–1, turning angles 30°–150° and 36
    /// light/view pairs, in 40 slices: every slice's specular part and
    /// first moment within 1e-5 of the whole sweep's (measured 1.2e-6 and
    /// 3.1e-6; the worst cases are printed).
    #[test]
    fn each_slice_matches_adaptive_quadrature() {
        use crate::edge_pass::integral::tests::adaptive;
        let (mut worst, mut worst_moment, mut checked) = (0.0f64, 0.0f64, 0);
        for rho in [0.05f64, 0.1, 0.3, 0.6, 1.0] {
            let pm = gold_metal(rho);
            for turn_deg in [30.0f64, 90.0, 150.0] {
                let turn = turn_deg.to_radians();
                let (u, w) = (DVec3::X, DVec3::Y);
                for (_, _, l, v) in light_view_pairs() {
                    let n = 40;
                    let bounds: Vec<f64> = (0..=n).map(|k| turn * k as f64 / n as f64).collect();
                    let slices = slice_responses(u, w, &bounds, l, v, &pm);
                    let Some((a, b)) = sweep_range(u, w, turn, l, v) else {
                        continue;
                    };
                    let spec = specular_integrand(&pm, u, w, l, v);
                    let f = |phi: f64| spec(phi)[0];
                    let g = |phi: f64| phi * spec(phi).iter().sum::<f64>();
                    let whole = adaptive(&f, a, b, 1e-11, 30);
                    let whole_moment = adaptive(&g, a, b, 1e-11, 30).abs();
                    if whole <= 1e-12 || whole_moment <= 1e-12 {
                        continue;
                    }
                    for (k, slice) in slices.iter().enumerate() {
                        let (lo, hi) = (bounds[k].max(a), bounds[k + 1].min(b));
                        let (f_ref, g_ref) = if hi > lo {
                            (
                                adaptive(&f, lo, hi, 1e-11, 30),
                                adaptive(&g, lo, hi, 1e-11, 30),
                            )
                        } else {
                            (0.0, 0.0)
                        };
                        worst = worst.max((slice.specular[0] - f_ref).abs() / whole);
                        worst_moment =
                            worst_moment.max((slice.moment - g_ref).abs() / whole_moment);
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 150, "only {checked} configurations lit");
        eprintln!(
            "slices: worst error {worst:e} (moment {worst_moment:e}) of the whole sweep's, over {checked} configurations"
        );
        assert!(worst <= 1e-5, "worst slice error {worst:e} of the whole");
        assert!(
            worst_moment <= 1e-5,
            "worst slice moment error {worst_moment:e} of the whole"
        );
    }

    #[test]
    fn facing_measure_is_the_integral_of_n_dot_v() {
        let (u, w) = (DVec3::Z, DVec3::X);
        let v = dir(0.7, 0.4);
        let n = 100_000;
        let (lo, hi) = (0.1, 1.4);
        let fine: f64 = (0..n)
            .map(|k| {
                let phi = lo + (hi - lo) * (k as f64 + 0.5) / n as f64;
                (phi.cos() * u + phi.sin() * w).dot(v).max(0.0) * (hi - lo) / n as f64
            })
            .sum();
        assert!((facing_measure(u, w, lo, hi, v) - fine).abs() < 1e-8);
    }
}
