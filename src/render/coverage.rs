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
//! areas (but for slivers under 1e-12 px wide, `SLIVER`, which round-off
//! would otherwise cut where two triangles share an edge). Coordinates are
//! local to the pixel, [0, 1]².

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

/// Most corners a clipped polygon holds. A convex polygon clipped by a
/// half-plane gains at most one corner, so this many allows the pixel's
/// four plus 28 cuts; a pixel that needs more is sampled instead.
const MAX_CORNERS: usize = 32;

/// A convex polygon of at most MAX_CORNERS corners, counter-clockwise,
/// held without allocation.
#[derive(Clone, Copy, Debug)]
pub struct Polygon {
    len: usize,
    corners: [[f64; 2]; MAX_CORNERS],
}

impl Polygon {
    /// The pixel [0, 1]².
    pub fn unit_square() -> Polygon {
        let mut p = Polygon {
            len: 4,
            corners: [[0.0; 2]; MAX_CORNERS],
        };
        p.corners[..4].copy_from_slice(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        p
    }

    pub fn corners(&self) -> &[[f64; 2]] {
        &self.corners[..self.len]
    }

    /// Sutherland–Hodgman: the part of this polygon in half-plane `h`,
    /// into `out`; false (with `out` unusable) when it would not fit.
    pub fn clip_into(&self, h: HalfPlane, out: &mut Polygon) -> bool {
        if self.len >= MAX_CORNERS {
            return false;
        }
        out.len = 0;
        clip_corners(self.corners(), h, |p| {
            out.corners[out.len] = p;
            out.len += 1;
        });
        true
    }

    /// Whether the polygon has an area worth keeping.
    fn is_solid(&self) -> bool {
        solid(self.corners())
    }
}

/// Sutherland–Hodgman: the corners of the part of convex `poly` in
/// half-plane `h`, in order, each given to `put` (at most one more than
/// `poly` has).
#[inline]
fn clip_corners(poly: &[[f64; 2]], h: HalfPlane, mut put: impl FnMut([f64; 2])) {
    let n = poly.len();
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (dp, dq) = (h.eval(p), h.eval(q));
        if dp >= 0.0 {
            put(p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            let t = dp / (dp - dq);
            put([p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]);
        }
    }
}

/// Whether corners `poly` make a polygon with an area worth keeping.
fn solid(poly: &[[f64; 2]]) -> bool {
    poly.len() >= 3 && area(poly) > MIN_AREA
}

/// Convex polygons one after another: their corners in one vector, each
/// polygon a range of it, so that keeping a piece copies only its corners
/// (a [`Polygon`] is MAX_CORNERS corners long).
#[derive(Default)]
struct Pieces {
    corners: Vec<[f64; 2]>,
    ends: Vec<usize>,
}

impl Pieces {
    fn clear(&mut self) {
        self.corners.clear();
        self.ends.clear();
    }

    fn len(&self) -> usize {
        self.ends.len()
    }

    fn push(&mut self, poly: &[[f64; 2]]) {
        self.corners.extend_from_slice(poly);
        self.ends.push(self.corners.len());
    }

    fn iter(&self) -> impl Iterator<Item = &[[f64; 2]]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts
            .zip(&self.ends)
            .map(|(start, &end)| &self.corners[start..end])
    }
}

/// A piece being clipped in [`subtract`], and the polygons it is clipped
/// into: kept across calls so that no call allocates.
#[derive(Default)]
struct ClipScratch {
    inside: Vec<[f64; 2]>,
    next: Vec<[f64; 2]>,
    outside: Vec<[f64; 2]>,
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

/// How far (in pixels) a piece may reach across a half-plane's line and
/// still count as wholly on one side of it in [`subtract`]: what it then
/// keeps or drops wrongly is a sliver of at most this width across the
/// pixel, about MIN_AREA. Corners on a line shared by two triangles (the
/// same edge, walked both ways) lie within about 1e-15 px of it.
const SLIVER: f64 = 1e-12;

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
    let mut scratch = Polygon::unit_square();
    let mut out = Vec::new();
    let mut pieces = Pieces::default();
    let mut kept = Pieces::default();
    let mut clip = ClipScratch::default();
    for (i, t) in tris.iter().enumerate() {
        let mut poly = Polygon::unit_square();
        for &h in &t.edges {
            if !poly.clip_into(h, &mut scratch) {
                return None;
            }
            std::mem::swap(&mut poly, &mut scratch);
        }
        if !poly.is_solid() {
            continue;
        }
        pieces.clear();
        pieces.push(poly.corners());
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
            let planes = [u.edges[0], u.edges[1], u.edges[2], d];
            let region = if coplanar { &planes[..3] } else { &planes[..] };
            if !subtract(&pieces, region, &mut kept, &mut clip) {
                return None;
            }
            std::mem::swap(&mut pieces, &mut kept);
            if pieces.len() == 0 {
                break;
            }
            if pieces.len() > MAX_PIECES {
                return None;
            }
        }
        let (mut a2, mut mx, mut my) = (0.0, 0.0, 0.0);
        for p in pieces.iter() {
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

/// Each of `pieces` minus the convex region where every half-plane of
/// `region` (at most four) holds, into `out`; false when a piece outgrows
/// MAX_CORNERS.
fn subtract(
    pieces: &Pieces,
    region: &[HalfPlane],
    out: &mut Pieces,
    scratch: &mut ClipScratch,
) -> bool {
    out.clear();
    // Within SLIVER of a line counts as on its side: a piece beside a
    // shared edge touches the neighbour's half-plane only through the
    // round-off of its corners.
    // (A region is a triangle's three edges and at most one depth plane.)
    let mut slivers = [0.0; 4];
    for (i, h) in region.iter().enumerate() {
        slivers[i] = SLIVER * (h.a * h.a + h.b * h.b).sqrt();
    }
    for piece in pieces.iter() {
        // Wholly outside one half-plane: outside the region, kept whole.
        // Wholly inside every one: hidden. (Either way the clipping below
        // would give the same area, to within the slivers, in more
        // pieces.)
        let side = |h: &HalfPlane| {
            // Plain comparisons (the values are finite; `f64::min` also
            // orders NaN, which costs more), and the sign of a zero
            // changes no test below.
            let mut d = piece.iter().map(|&p| h.eval(p));
            let first = d.next().unwrap_or(0.0);
            d.fold((first, first), |(lo, hi), v| {
                (if v < lo { v } else { lo }, if v > hi { v } else { hi })
            })
        };
        let mut all_inside = true;
        let mut outside_one = false;
        for (h, &sliver) in region.iter().zip(&slivers) {
            let (lo, hi) = side(h);
            if hi < sliver {
                outside_one = true;
                break;
            }
            all_inside &= lo >= -sliver;
        }
        if outside_one {
            out.push(piece);
            continue;
        }
        if all_inside {
            continue;
        }
        let ClipScratch {
            inside,
            next,
            outside,
        } = scratch;
        inside.clear();
        inside.extend_from_slice(piece);
        for &h in region {
            if inside.len() >= MAX_CORNERS {
                return false;
            }
            // The part outside h is outside the region: keep it.
            outside.clear();
            clip_corners(inside, h.complement(), |p| outside.push(p));
            if solid(outside) {
                out.push(outside);
            }
            next.clear();
            clip_corners(inside, h, |p| next.push(p));
            std::mem::swap(inside, next);
            if !solid(inside) {
                break;
            }
        }
        // What is left of `inside` lies in the region: hidden.
    }
    true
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
        let mut rng = crate::test_rng::XorShift::new(0x9e3779b97f4a7c15);
        let mut rnd = move || rng.unit();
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
