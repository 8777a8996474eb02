//! Exact box-filter coverage of one pixel by triangles, hidden surfaces
//! removed, in closed form.
//!
//! A triangle's visible part of the unit pixel is the pixel clipped by the
//! triangle's three edges, minus, for every other triangle, the part of that
//! triangle which is nearer. Nearer is a half-plane: the depth key (1/z in
//! perspective, −z in orthographic) is affine on the screen for a planar
//! triangle, so key_U − key_T ≥ 0 is linear in (x, y). A convex polygon
//! minus a convex polygon bounded by k half-planes is at most k convex
//! pieces (Sutherland–Hodgman against each half-plane's complement in turn),
//! so every visible part is a short list of convex polygons with exact
//! areas. Coordinates are local to the pixel, [0, 1]².

/// The half-plane a·x + b·y + c ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl HalfPlane {
    /// The left of the directed line p → q (inside a counter-clockwise
    /// triangle): the edge function (q − p) × (x − p) ≥ 0.
    pub fn left_of(p: [f64; 2], q: [f64; 2]) -> HalfPlane {
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        HalfPlane {
            a: -dy,
            b: dx,
            c: dy * p[0] - dx * p[1],
        }
    }

    #[inline]
    fn eval(&self, p: [f64; 2]) -> f64 {
        self.a * p[0] + self.b * p[1] + self.c
    }

    fn complement(self) -> HalfPlane {
        HalfPlane {
            a: -self.a,
            b: -self.b,
            c: -self.c,
        }
    }
}

/// One triangle as the coverage sees it: its edges as inward half-planes,
/// its depth key as an affine function (key = a·x + b·y + c, larger is
/// nearer), and its id (the tie-break: at equal keys the smaller id wins,
/// as the sampled raster decides).
#[derive(Clone, Copy, Debug)]
pub struct CoverTri {
    pub edges: [HalfPlane; 3],
    pub key: HalfPlane,
    pub id: u32,
}

/// Sutherland–Hodgman: the part of convex `poly` in half-plane `h`.
pub fn clip(poly: &[[f64; 2]], h: HalfPlane, out: &mut Vec<[f64; 2]>) {
    out.clear();
    let n = poly.len();
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (dp, dq) = (h.eval(p), h.eval(q));
        if dp >= 0.0 {
            out.push(p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            let t = dp / (dp - dq);
            out.push([p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]);
        }
    }
}

/// Signed area × 2 and first moments × 6 (the shoelace sums).
fn moments(poly: &[[f64; 2]]) -> (f64, f64, f64) {
    let (mut a2, mut mx, mut my) = (0.0, 0.0, 0.0);
    let n = poly.len();
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let cross = p[0] * q[1] - q[0] * p[1];
        a2 += cross;
        mx += (p[0] + q[0]) * cross;
        my += (p[1] + q[1]) * cross;
    }
    (a2, mx, my)
}

/// Area of a simple polygon.
pub fn area(poly: &[[f64; 2]]) -> f64 {
    (0.5 * moments(poly).0).abs()
}

/// Pieces smaller than this (in pixels²) are dropped: below every
/// tolerance, and they keep round-off slivers from multiplying.
const MIN_AREA: f64 = 1e-12;

/// Most triangles, and most pieces, a pixel is solved for exactly; beyond
/// that the caller samples it instead.
pub const MAX_TRIANGLES: usize = 16;
const MAX_PIECES: usize = 512;

/// What part of the pixel a triangle covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Visible {
    /// Index into the slice given to [`visible_parts`].
    pub index: usize,
    /// Visible area, as a fraction of the pixel.
    pub area: f64,
    /// Centroid of the visible part (pixel-local).
    pub centroid: [f64; 2],
}

/// The visible part of the pixel [0, 1]² of each triangle that has one, or
/// None when there are too many triangles or pieces to solve exactly.
pub fn visible_parts(tris: &[CoverTri]) -> Option<Vec<Visible>> {
    if tris.len() > MAX_TRIANGLES {
        return None;
    }
    let square = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut scratch = Vec::with_capacity(8);
    let mut out = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        let mut poly = square.clone();
        for &h in &t.edges {
            clip(&poly, h, &mut scratch);
            std::mem::swap(&mut poly, &mut scratch);
        }
        if poly.len() < 3 || area(&poly) <= MIN_AREA {
            continue;
        }
        let mut pieces = vec![poly];
        for (j, u) in tris.iter().enumerate() {
            if j == i || u.id == t.id {
                continue;
            }
            // Where u is nearer than t: key_u − key_t ≥ 0 (a plane), or
            // everywhere / nowhere when the two are coplanar.
            let d = HalfPlane {
                a: u.key.a - t.key.a,
                b: u.key.b - t.key.b,
                c: u.key.c - t.key.c,
            };
            let scale = t.key.a.abs() + t.key.b.abs() + t.key.c.abs();
            let coplanar = d.a.abs() + d.b.abs() + d.c.abs() <= 1e-12 * scale;
            if coplanar && u.id > t.id {
                continue;
            }
            let mut subtrahend: Vec<HalfPlane> = u.edges.to_vec();
            if !coplanar {
                subtrahend.push(d);
            }
            pieces = subtract(pieces, &subtrahend, &mut scratch);
            if pieces.is_empty() {
                break;
            }
            if pieces.len() > MAX_PIECES {
                return None;
            }
        }
        let (mut a2, mut mx, mut my) = (0.0, 0.0, 0.0);
        for p in &pieces {
            let (pa, px, py) = moments(p);
            // Clipping keeps every piece's orientation: all are counter-
            // clockwise like the square, so the sums add.
            a2 += pa;
            mx += px;
            my += py;
        }
        let a = 0.5 * a2;
        if a > MIN_AREA {
            out.push(Visible {
                index: i,
                area: a,
                centroid: [mx / (3.0 * a2), my / (3.0 * a2)],
            });
        }
    }
    Some(out)
}

/// Each piece minus the convex region where every half-plane of
/// `region` holds.
fn subtract(
    pieces: Vec<Vec<[f64; 2]>>,
    region: &[HalfPlane],
    scratch: &mut Vec<[f64; 2]>,
) -> Vec<Vec<[f64; 2]>> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        let mut inside = piece;
        for &h in region {
            // The part outside h is outside the region: keep it.
            clip(&inside, h.complement(), scratch);
            if scratch.len() >= 3 && area(scratch) > MIN_AREA {
                out.push(scratch.clone());
            }
            clip(&inside, h, scratch);
            std::mem::swap(&mut inside, scratch);
            if inside.len() < 3 || area(&inside) <= MIN_AREA {
                break;
            }
        }
        // What is left of `inside` lies in the region: hidden.
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle with corners (counter-clockwise) in pixel-local
    /// coordinates and a constant depth key.
    fn tri(corners: [[f64; 2]; 3], key: f64, id: u32) -> CoverTri {
        let edge = HalfPlane::left_of;
        let [a, b, c] = corners;
        CoverTri {
            edges: [edge(b, c), edge(c, a), edge(a, b)],
            key: HalfPlane {
                a: 0.0,
                b: 0.0,
                c: key,
            },
            id,
        }
    }

    /// Dense midpoint sampling of the same visibility rule, to 1/N² per
    /// straight edge crossing.
    fn sampled(tris: &[CoverTri], n: usize) -> Vec<f64> {
        let mut hits = vec![0usize; tris.len()];
        for i in 0..n {
            for j in 0..n {
                let p = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64];
                let mut best: Option<(usize, f64)> = None;
                for (k, t) in tris.iter().enumerate() {
                    if t.edges.iter().all(|h| h.eval(p) >= 0.0) {
                        let key = t.key.eval(p);
                        let wins = match best {
                            None => true,
                            Some((b, bk)) => key > bk || (key == bk && t.id < tris[b].id),
                        };
                        if wins {
                            best = Some((k, key));
                        }
                    }
                }
                if let Some((k, _)) = best {
                    hits[k] += 1;
                }
            }
        }
        hits.iter().map(|&h| h as f64 / (n * n) as f64).collect()
    }

    #[test]
    fn half_pixel_triangle_has_area_one_half() {
        let t = tri([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 1.0, 0);
        let v = visible_parts(&[t]).unwrap();
        assert!((v[0].area - 0.5).abs() < 1e-15);
        assert!((v[0].centroid[0] - 1.0 / 3.0).abs() < 1e-15);
        assert!((v[0].centroid[1] - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn a_nearer_triangle_hides_what_it_covers() {
        // Far: the whole pixel. Near: the lower-left half. Closed form:
        // the far one keeps exactly the upper-right half.
        let far = tri([[-1.0, -1.0], [3.0, -1.0], [-1.0, 3.0]], 1.0, 0);
        let near = tri([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 2.0, 1);
        let v = visible_parts(&[far, near]).unwrap();
        assert_eq!(v.len(), 2);
        assert!((v[0].area - 0.5).abs() < 1e-14, "{v:?}");
        assert!((v[1].area - 0.5).abs() < 1e-14, "{v:?}");
        assert!((v[0].centroid[0] - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn interpenetrating_triangles_split_at_their_intersection() {
        // Two pixel-covering triangles whose keys cross at x = 0.3: the
        // first is nearer left of it, the second right of it.
        let mut a = tri([[-1.0, -1.0], [3.0, -1.0], [-1.0, 3.0]], 0.0, 0);
        let mut b = a;
        b.id = 1;
        a.key = HalfPlane {
            a: -1.0,
            b: 0.0,
            c: 0.3,
        };
        b.key = HalfPlane {
            a: 1.0,
            b: 0.0,
            c: -0.3,
        };
        let v = visible_parts(&[a, b]).unwrap();
        assert!((v[0].area - 0.3).abs() < 1e-14, "{v:?}");
        assert!((v[1].area - 0.7).abs() < 1e-14, "{v:?}");
    }

    #[test]
    fn random_overlaps_match_dense_sampling() {
        // Deterministic pseudo-random triangles at random (tilted) depths:
        // the exact areas against a 1024² midpoint raster, whose error per
        // edge crossing is below 1/1024 of the pixel.
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..40 {
            let mut tris = Vec::new();
            for id in 0..4 {
                let mut c = [[0.0; 2]; 3];
                for p in &mut c {
                    *p = [rnd() * 2.0 - 0.5, rnd() * 2.0 - 0.5];
                }
                let cross = (c[1][0] - c[0][0]) * (c[2][1] - c[0][1])
                    - (c[1][1] - c[0][1]) * (c[2][0] - c[0][0]);
                if cross < 0.0 {
                    c.swap(1, 2);
                }
                let mut t = tri(c, 0.0, id);
                t.key = HalfPlane {
                    a: rnd() - 0.5,
                    b: rnd() - 0.5,
                    c: rnd(),
                };
                tris.push(t);
            }
            let exact = visible_parts(&tris).unwrap();
            let dense = sampled(&tris, 1024);
            for (k, d) in dense.iter().enumerate() {
                let e = exact.iter().find(|v| v.index == k).map_or(0.0, |v| v.area);
                assert!((e - d).abs() < 4e-3, "triangle {k}: exact {e} sampled {d}");
            }
        }
    }
}
