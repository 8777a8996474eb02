//! The four cosines the BSDF takes at one fillet normal, N·L, N·V, N·H and
//! H·L, with L and V taken at the fillet point itself, from scalars set up
//! once per φ-integral rather than from vectors at every quadrature node.
//!
//! The fillet point of geometric normal G is X = B + s G (B the axis point,
//! s = ±r). A point source at P (a point or spot light, a perspective
//! eye) is seen from X along (D − s G)/|D − s G| with D = P − B, and
//! |D − s G|² = D·D − 2 s G·D + s², so with N the shading normal
//!   N·L = (N·D − s N·G) / |D − s G|.
//! A parallel source (the sun, an orthographic eye) has a fixed direction.
//! Between the two directions, L·V is (D_L − s G)·(D_V − s G) over both
//! lengths for two point sources, and |L + V| = √(2 + 2 L·V) gives
//! N·H = (N·L + N·V)/|L + V| and H·L = (1 + L·V)/|L + V| = |L + V|/2.
//! N·D, G·D and N·G are dot products with N = cos φ U' + sin φ W' and
//! G = cos ψ U + sin ψ W, two terms each from products set up once.

use glam::DVec3;

use crate::render::scene::Toward;

/// The cosines of [`crate::shade::principled::ViewSetup::eval_cos_split`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cosines {
    pub nl: f64,
    pub nv: f64,
    pub nh: f64,
    pub hl: f64,
}

impl Cosines {
    /// From unit vectors: the normal, the light and view directions and
    /// their half vector.
    pub fn of(n: DVec3, l: DVec3, v: DVec3, h: DVec3) -> Cosines {
        Cosines {
            nl: n.dot(l),
            nv: n.dot(v),
            nh: n.dot(h),
            hl: h.dot(l),
        }
    }
}

/// Four sets of [`Cosines`], by cosine then lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cosines4 {
    pub nl: [f64; 4],
    pub nv: [f64; 4],
    pub nh: [f64; 4],
    pub hl: [f64; 4],
}

/// The cosines at the nodes of a sweep: at angle φ, with the shading and
/// geometric normals' (sin, cos), one node at a time or four. Closures
/// `Fn(φ, shading, geometric) -> Cosines` are sweeps that take four nodes
/// one at a time.
pub trait SweepCosines {
    fn at(&self, phi: f64, shading: (f64, f64), geometric: (f64, f64)) -> Cosines;

    /// Four nodes: their angles, and the shading and geometric normals'
    /// sines and cosines by lane.
    fn at4(
        &self,
        phi: [f64; 4],
        shading: ([f64; 4], [f64; 4]),
        geometric: ([f64; 4], [f64; 4]),
    ) -> Cosines4 {
        let each: [Cosines; 4] = std::array::from_fn(|k| {
            self.at(
                phi[k],
                (shading.0[k], shading.1[k]),
                (geometric.0[k], geometric.1[k]),
            )
        });
        Cosines4 {
            nl: each.map(|c| c.nl),
            nv: each.map(|c| c.nv),
            nh: each.map(|c| c.nh),
            hl: each.map(|c| c.hl),
        }
    }
}

impl<F: Fn(f64, (f64, f64), (f64, f64)) -> Cosines> SweepCosines for F {
    fn at(&self, phi: f64, shading: (f64, f64), geometric: (f64, f64)) -> Cosines {
        self(phi, shading, geometric)
    }
}

impl SweepCosines for FilletCosines {
    fn at(&self, _: f64, shading: (f64, f64), geometric: (f64, f64)) -> Cosines {
        FilletCosines::at(self, shading, geometric)
    }

    fn at4(
        &self,
        _: [f64; 4],
        shading: ([f64; 4], [f64; 4]),
        geometric: ([f64; 4], [f64; 4]),
    ) -> Cosines4 {
        FilletCosines::at4(self, shading, geometric)
    }
}

/// A frame's two axes dotted with a vector: X·(cos φ A + sin φ B) =
/// cos φ x[0] + sin φ x[1].
#[derive(Clone, Copy, Debug)]
struct Across([f64; 2]);

impl Across {
    fn new(a: DVec3, b: DVec3, x: DVec3) -> Across {
        Across([a.dot(x), b.dot(x)])
    }

    #[inline]
    fn at(&self, (sin, cos): (f64, f64)) -> f64 {
        cos * self.0[0] + sin * self.0[1]
    }
}

/// One source (the light or the eye) as the fillet sees it.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// D = P − B: D·D, and D across the shading and the geometric frame.
    Point {
        dd: f64,
        shading: Across,
        geometric: Across,
    },
    /// The fixed unit direction, across both frames.
    Parallel { shading: Across, geometric: Across },
}

/// A source's direction at the fillet point: N·X, 1/|D − s G| (1 for a
/// parallel source) and G·D (G·X for a parallel one), for L·V.
#[derive(Clone, Copy, Debug)]
struct Seen {
    cos: f64,
    inv_len: f64,
    g_dot: f64,
}

/// The set-up of [`Cosines`] along one fillet sweep at one axis point.
#[derive(Clone, Copy, Debug)]
pub struct FilletCosines {
    light: Source,
    view: Source,
    /// s = ±r: X = B + s G.
    offset: f64,
    /// N·G = cos φ cos ψ nu_u + cos φ sin ψ nu_w + sin φ cos ψ nw_u +
    /// sin φ sin ψ nw_w (U', W' the shading frame, U, W the geometric).
    cross: [f64; 4],
    /// The shading normal is the geometric one (flat faces).
    same: bool,
    /// D_L·D_V, with a parallel source's direction for its D.
    d_dot: f64,
}

impl FilletCosines {
    /// For the light and the eye (`light`, `view`), the axis point `axis`,
    /// the fillet's offset `offset` (X = axis + offset G), the shading frame
    /// (`su`, `sw`) and the geometric one (`gu`, `gw`); `same` when they
    /// are one frame with one angle.
    pub fn new(
        light: Toward,
        view: Toward,
        axis: DVec3,
        offset: f64,
        (su, sw): (DVec3, DVec3),
        (gu, gw): (DVec3, DVec3),
        same: bool,
    ) -> FilletCosines {
        // D = P − B for a point source, the direction for a parallel one.
        let vector = |t: Toward| match t {
            Toward::Point(p) => p - axis,
            Toward::Parallel(dir) => dir,
        };
        let source = |t: Toward| {
            let d = vector(t);
            let (shading, geometric) = (Across::new(su, sw, d), Across::new(gu, gw, d));
            match t {
                Toward::Point(_) => Source::Point {
                    dd: d.length_squared(),
                    shading,
                    geometric,
                },
                Toward::Parallel(_) => Source::Parallel { shading, geometric },
            }
        };
        FilletCosines {
            light: source(light),
            view: source(view),
            d_dot: vector(light).dot(vector(view)),
            offset,
            cross: [su.dot(gu), su.dot(gw), sw.dot(gu), sw.dot(gw)],
            same,
        }
    }

    /// The cosines at shading angle φ and geometric angle ψ, given as
    /// (sin, cos) pairs (ψ is ignored when the frames are the same).
    #[inline]
    pub fn at(&self, shading: (f64, f64), geometric: (f64, f64)) -> Cosines {
        let geometric = if self.same { shading } else { geometric };
        let n_dot_g = if self.same {
            1.0
        } else {
            let ((ss, cs), (sg, cg)) = (shading, geometric);
            let c = &self.cross;
            cs * (cg * c[0] + sg * c[1]) + ss * (cg * c[2] + sg * c[3])
        };
        let s = self.offset;
        let seen = |source: &Source| match source {
            Source::Point {
                dd,
                shading: across_n,
                geometric: across_g,
                ..
            } => {
                let n_dot = across_n.at(shading);
                let g_dot = if self.same {
                    n_dot
                } else {
                    across_g.at(geometric)
                };
                let inv_len = (dd - 2.0 * s * g_dot + s * s).sqrt().recip();
                Seen {
                    cos: (n_dot - s * n_dot_g) * inv_len,
                    inv_len,
                    g_dot,
                }
            }
            Source::Parallel {
                shading: across_n,
                geometric: across_g,
                ..
            } => Seen {
                cos: across_n.at(shading),
                inv_len: 1.0,
                // G·X, which L·V needs beside a point source.
                g_dot: across_g.at(geometric),
            },
        };
        let (l, v) = (seen(&self.light), seen(&self.view));
        // L·V at the fillet point: (D_L − s G)·(D_V − s G) over both
        // lengths, with a parallel source's direction for its D − s G and
        // no s G term of its own.
        let lv = match (&self.light, &self.view) {
            (Source::Point { .. }, Source::Point { .. }) => {
                (self.d_dot - s * (l.g_dot + v.g_dot) + s * s) * l.inv_len * v.inv_len
            }
            (Source::Point { .. }, Source::Parallel { .. }) => {
                (self.d_dot - s * v.g_dot) * l.inv_len
            }
            (Source::Parallel { .. }, Source::Point { .. }) => {
                (self.d_dot - s * l.g_dot) * v.inv_len
            }
            (Source::Parallel { .. }, Source::Parallel { .. }) => self.d_dot,
        };
        let sum = (2.0 + 2.0 * lv).max(0.0).sqrt();
        Cosines {
            nl: l.cos,
            nv: v.cos,
            nh: (l.cos + v.cos) / sum,
            hl: 0.5 * sum,
        }
    }

    /// [`FilletCosines::at`] at four nodes, given the shading and
    /// geometric normals' (sines, cosines) by lane: the same values to the
    /// bit, as lane loops that a compiler can vectorise.
    #[inline]
    pub fn at4(&self, (ss, cs): ([f64; 4], [f64; 4]), geometric: ([f64; 4], [f64; 4])) -> Cosines4 {
        let (sg, cg) = if self.same { (ss, cs) } else { geometric };
        let mut n_dot_g = [1.0; 4];
        if !self.same {
            let c = &self.cross;
            for k in 0..4 {
                n_dot_g[k] =
                    cs[k] * (cg[k] * c[0] + sg[k] * c[1]) + ss[k] * (cg[k] * c[2] + sg[k] * c[3]);
            }
        }
        let s = self.offset;
        // Per source: (cos, inv_len, g_dot) by lane.
        let seen = |source: &Source| -> ([f64; 4], [f64; 4], [f64; 4]) {
            let (mut cos, mut inv_len, mut g_dot) = ([0.0; 4], [1.0; 4], [0.0; 4]);
            match *source {
                Source::Point {
                    dd,
                    shading: across_n,
                    geometric: across_g,
                } => {
                    for k in 0..4 {
                        let n_dot = across_n.at((ss[k], cs[k]));
                        g_dot[k] = if self.same {
                            n_dot
                        } else {
                            across_g.at((sg[k], cg[k]))
                        };
                        inv_len[k] = (dd - 2.0 * s * g_dot[k] + s * s).sqrt().recip();
                        cos[k] = (n_dot - s * n_dot_g[k]) * inv_len[k];
                    }
                }
                Source::Parallel {
                    shading: across_n,
                    geometric: across_g,
                } => {
                    for k in 0..4 {
                        cos[k] = across_n.at((ss[k], cs[k]));
                        g_dot[k] = across_g.at((sg[k], cg[k]));
                    }
                }
            }
            (cos, inv_len, g_dot)
        };
        let ((l_cos, l_inv, l_g), (v_cos, v_inv, v_g)) = (seen(&self.light), seen(&self.view));
        let d = self.d_dot;
        let mut lv = [d; 4];
        match (&self.light, &self.view) {
            (Source::Point { .. }, Source::Point { .. }) => {
                for k in 0..4 {
                    lv[k] = (d - s * (l_g[k] + v_g[k]) + s * s) * l_inv[k] * v_inv[k];
                }
            }
            (Source::Point { .. }, Source::Parallel { .. }) => {
                for k in 0..4 {
                    lv[k] = (d - s * v_g[k]) * l_inv[k];
                }
            }
            (Source::Parallel { .. }, Source::Point { .. }) => {
                for k in 0..4 {
                    lv[k] = (d - s * l_g[k]) * v_inv[k];
                }
            }
            (Source::Parallel { .. }, Source::Parallel { .. }) => {}
        }
        let mut out = Cosines4 {
            nl: l_cos,
            nv: v_cos,
            nh: [0.0; 4],
            hl: [0.0; 4],
        };
        for k in 0..4 {
            let sum = (2.0 + 2.0 * lv[k]).max(0.0).sqrt();
            out.nh[k] = (l_cos[k] + v_cos[k]) / sum;
            out.hl[k] = 0.5 * sum;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the vectors themselves: the fillet point X = B + s G, L and
    /// V from X towards each source, H = (L + V)/|L + V|, dotted with the
    /// shading normal. Point and parallel sources in every pairing, flat
    /// and smooth-shaded sweeps, sources 2 to 50 fillet radii away: equal
    /// within 1e-12 (round-off of terms of size 1).
    #[test]
    fn cosines_match_the_vectors_at_the_fillet_point() {
        let mut rng = crate::test_rng::XorShift::new(7);
        let mut rnd = move || rng.unit();
        let mut unit = || {
            DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5)
                .try_normalize()
                .unwrap_or(DVec3::X)
        };
        let frame = |a: DVec3, b: DVec3| {
            let w = (b - b.dot(a) * a).normalize();
            (a, w)
        };
        let (mut worst, mut checked) = (0.0f64, 0);
        for case in 0..400 {
            let (gu, gw) = frame(unit(), unit());
            let same = case % 2 == 0;
            let (su, sw) = if same {
                (gu, gw)
            } else {
                frame(unit(), unit())
            };
            let axis = unit() * 0.3;
            let offset = if case % 3 == 0 { -0.05 } else { 0.05 };
            let far = 0.1 + 2.4 * (case % 7) as f64 / 6.0;
            let source = |k: usize, d: DVec3| {
                if (case >> k) % 2 == 0 {
                    Toward::Point(axis + d * far)
                } else {
                    Toward::Parallel(d)
                }
            };
            let (light, view) = (source(1, unit()), source(2, unit()));
            let fc = FilletCosines::new(light, view, axis, offset, (su, sw), (gu, gw), same);
            for k in 0..8 {
                let phi = -1.0 + 0.4 * k as f64;
                let psi = if same { phi } else { 0.3 + 0.25 * k as f64 };
                let (n, g) = (
                    phi.cos() * su + phi.sin() * sw,
                    psi.cos() * gu + psi.sin() * gw,
                );
                let x = axis + offset * g;
                let towards = |t: Toward| match t {
                    Toward::Point(p) => (p - x).normalize(),
                    Toward::Parallel(d) => d,
                };
                let (l, v) = (towards(light), towards(view));
                let Some(h) = (l + v).try_normalize() else {
                    continue;
                };
                let want = Cosines::of(n, l, v, h);
                let got = fc.at(phi.sin_cos(), psi.sin_cos());
                for (a, b) in [
                    (got.nl, want.nl),
                    (got.nv, want.nv),
                    (got.nh, want.nh),
                    (got.hl, want.hl),
                ] {
                    worst = worst.max((a - b).abs());
                }
                checked += 1;
            }
            // Four nodes at once are the four one at a time, to the bit.
            for k in 0..2 {
                let phi = [0, 1, 2, 3].map(|j| -1.0 + 0.4 * (4 * k + j) as f64);
                let psi = phi.map(|p| if same { p } else { 0.3 + 0.6 * p });
                let lanes = |x: [f64; 4]| (x.map(f64::sin), x.map(f64::cos));
                let four = fc.at4(lanes(phi), lanes(psi));
                for j in 0..4 {
                    let one = fc.at(phi[j].sin_cos(), psi[j].sin_cos());
                    let bits = |c: [f64; 4]| c[j].to_bits();
                    assert_eq!(
                        [bits(four.nl), bits(four.nv), bits(four.nh), bits(four.hl)],
                        [one.nl, one.nv, one.nh, one.hl].map(f64::to_bits),
                        "case {case}, node {j}"
                    );
                }
            }
        }
        assert!(checked > 3000, "{checked} checked");
        assert!(worst < 1e-12, "worst difference {worst:e}");
    }
}
