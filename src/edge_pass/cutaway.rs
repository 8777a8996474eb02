//! Shadows cast by the bevelled solid, not the sharp one, for the edge
//! pass: a convex fillet of radius r and turning angle θ cuts away the
//! wedge between its two faces' strips (each r tan(θ/2) wide along the
//! edge) and its arc. A shadow ray that meets a face inside such a strip
//! enters that wedge; it is blocked there only if it meets the fillet's
//! own surface before it leaves the wedge through the other strip. So a
//! hit in a strip counts only where the ray segment meets the fillet's
//! cylinder on its arc (within the sweep and along the edge); else the
//! traversal goes on ([`Bvh::occluded_where`]), and a ray that enters the
//! solid further on meets another face there.
//!
//! Without this, light grazing past a filleted edge is blocked by the
//! sharp corner: on a plate with a boss lit from behind, low, the boss's
//! top back edge, whose rim light passes 2 mm above the plate's filleted
//! back edge, kept 3% of the band flux that Cycles renders for the
//! bevelled part. The face pass keeps the sharp solid's shadows: its truth
//! is the unbevelled render. Concave fillets (coves) add material in front
//! of their faces and cut no strip out of what shadows others; for their
//! own shadow rays see [`CutAway::fillet_lit`].

use std::f64::consts::TAU;

use glam::DVec3;

use crate::render::bvh::Bvh;
use crate::render::scene::{Light, Scene, WorldEdge};

/// Slack on the strip's width and the arc's ends, relative to r: the hit
/// points are float32.
const SLACK: f64 = 1e-4;

/// Per triangle, the convex fillets whose strips lie on it (by edge
/// index), as offsets into one list.
pub struct CutAway<'a> {
    bvh: &'a Bvh,
    edges: &'a [WorldEdge],
    starts: Vec<u32>,
    by_triangle: Vec<u32>,
}

impl<'a> CutAway<'a> {
    /// The strips of every convex fillet of `scene`, on its two faces'
    /// triangles, for shadow rays against `bvh` (the scene's).
    pub fn new(scene: &'a Scene, bvh: &'a Bvh) -> CutAway<'a> {
        let tris = scene.triangles.len();
        let mut starts = vec![0u32; tris + 1];
        let convex = || {
            scene
                .edges
                .iter()
                .enumerate()
                .filter(|(_, e)| !e.concave && e.radius > 0.0)
        };
        for (_, e) in convex() {
            for &t in &e.faces {
                if (t as usize) < tris {
                    starts[t as usize + 1] += 1;
                }
            }
        }
        for t in 0..tris {
            starts[t + 1] += starts[t];
        }
        let mut next = starts.clone();
        let mut by_triangle = vec![0u32; starts[tris] as usize];
        for (i, e) in convex() {
            for &t in &e.faces {
                if (t as usize) < tris {
                    by_triangle[next[t as usize] as usize] = i as u32;
                    next[t as usize] += 1;
                }
            }
        }
        CutAway {
            bvh,
            edges: &scene.edges,
            starts,
            by_triangle,
        }
    }

    /// Whether the segment from `origin` along unit `dir` up to `reach`
    /// meets the bevelled solid, other than the triangles in `ignore`.
    pub fn occluded(&self, origin: DVec3, dir: DVec3, reach: f64, ignore: &[u32]) -> bool {
        self.bvh
            .occluded_where(origin, dir, reach, ignore, &|tri, t| {
                self.counts(tri, origin, dir, t, reach)
            })
    }

    /// Whether `light` reaches the point `x` of edge `e`'s fillet, of
    /// normal `n` there, past the bevelled solid; `eps` lifts the ray off
    /// the surface. The light's direction is taken from the point itself:
    /// an occluder some distance away turns a direction error into a
    /// shadow boundary misplaced by that distance times it.
    ///
    /// A convex fillet lies inside the sharp solid, in the wedge that the
    /// bevel cuts away between its faces' planes: the ray leaves that
    /// wedge through one of them, and what it meets before (the faces' own
    /// neighbours, the next facet of a tessellated rim) is no longer
    /// there. It starts where it leaves, and its own two triangles do not
    /// shadow it.
    ///
    /// A concave fillet (a cove) lies outside the sharp solid, in front of
    /// its faces, which the bevel cuts back by their strips. Its own
    /// triangles shadow it beyond their strips (a light behind one face's
    /// plane, grazing the other: that face stands between it and the
    /// cove), and the cove shadows itself where the ray meets its own arc
    /// again. A hit inside one of its own strips is not there: the ray
    /// meets the arc first (`cove_shadows_itself`).
    pub fn fillet_lit(&self, e: &WorldEdge, x: DVec3, n: DVec3, light: &Light, eps: f64) -> bool {
        let Some(inc) = light.incident(x) else {
            return false;
        };
        let l = inc.to_light;
        let inside = if e.concave {
            0.0
        } else {
            [e.u, super::splat::face_b_normal(e)]
                .iter()
                .filter(|f| f.dot(l) > 0.0)
                .map(|f| ((e.p0 - x).dot(*f) / f.dot(l)).max(0.0))
                .fold(f64::INFINITY, f64::min)
        };
        let inside = if inside.is_finite() { inside } else { 0.0 };
        let origin = x + n * eps + l * inside;
        let reach = if inc.distance.is_finite() {
            inc.distance - inside - 2.0 * eps
        } else {
            f64::INFINITY
        };
        if reach <= 0.0 {
            return true;
        }
        if !e.concave {
            return !self.occluded(origin, l, reach, &e.faces);
        }
        if cove_shadows_itself(e, origin, l, reach) {
            return false;
        }
        !self.bvh.occluded_where(origin, l, reach, &[], &|tri, t| {
            let own_strip = e.faces.contains(&tri) && in_strip(e, origin + l * t);
            !own_strip && self.counts(tri, origin, l, t, reach)
        })
    }

    /// Whether a blend point that the face pass's buffers hide behind
    /// triangle `tri` (the sample in front, `splat::hidden_behind`) is
    /// seen past the sharp corner that a convex fillet cut away: at
    /// screen position (sx, sy) and camera depth `depth`, with its own
    /// triangles `own`. The buffers see the sharp solid, which is the truth for the
    /// faces but not for what lies behind a filleted edge: a cove's foot
    /// behind a pocket's filleted rim shows, to a camera looking down into
    /// the pocket, further in than the sharp rim lets the buffers see. So
    /// where the sample in front lies in the strip of one of its
    /// triangle's convex fillets, a ray from the point to the eye decides,
    /// through the bevelled solid ([`CutAway::occluded`]).
    pub fn seen_past_cut(
        &self,
        scene: &Scene,
        tri: u32,
        (sx, sy, depth): (f64, f64, f64),
        own: &[u32],
    ) -> bool {
        let Some(strips) = self.strips_on(tri) else {
            return false;
        };
        let cam = &scene.camera;
        let (origin, dir) = cam.ray(sx, sy);
        // Where the pixel's ray meets the sample's triangle's plane.
        let [a, b, c] =
            scene.triangles[tri as usize].map(|v| scene.positions[v as usize].as_dvec3());
        let n = (b - a).cross(c - a);
        let facing = n.dot(dir);
        if facing.abs() <= 1e-300 {
            return false;
        }
        let front = origin + dir * ((a - origin).dot(n) / facing);
        let crossed = |i: &u32| in_strip(&self.edges[*i as usize], front);
        if !strips.iter().any(crossed) {
            return false;
        }
        // The point itself, `depth` in front of the camera on that ray.
        let along = depth / (-dir.dot(cam.back)).max(1e-300);
        // Where the ray meets the arc of a fillet whose strip it crosses,
        // that fillet hides the point: no traversal needed.
        if strips
            .iter()
            .filter(|i| crossed(i))
            .any(|&i| meets_arc(&self.edges[i as usize], origin, dir, along))
        {
            return false;
        }
        let eps = 1e-6 * scene.extent;
        let point = origin + dir * along;
        !self.occluded(point - dir * eps, -dir, along - 2.0 * eps, own)
    }

    /// Whether no point of triangle `tri`'s plane met by a ray through the
    /// screen rectangle `rect` ([x0, x1] × [y0, y1]) lies in the strip of
    /// one of its convex fillets. Then [`CutAway::seen_past_cut`] is
    /// false for every point behind that rectangle that a sample on `tri`
    /// hides. The rays through the rectangle meet the plane in the convex
    /// quadrilateral of its corners' hits (the camera's map from screen
    /// to a plane is projective, and its denominator, the ray's cosine to
    /// the plane's normal, keeps the sign it has at the corners), and a
    /// strip misses that quadrilateral when all four corners lie beyond
    /// one side of it. False wherever that does not settle it.
    pub fn no_strip_behind(&self, scene: &Scene, tri: u32, rect: [f64; 4]) -> bool {
        let Some(strips) = self.strips_on(tri) else {
            return true;
        };
        let [x0, x1, y0, y1] = rect;
        let [a, b, c] =
            scene.triangles[tri as usize].map(|v| scene.positions[v as usize].as_dvec3());
        let Some(n) = (b - a).cross(c - a).try_normalize() else {
            return false;
        };
        let rays = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)].map(|(x, y)| scene.camera.ray(x, y));
        let facing = rays.map(|(_, d)| n.dot(d));
        if !(facing.iter().all(|&f| f > 1e-12) || facing.iter().all(|&f| f < -1e-12)) {
            return false;
        }
        let hits: [DVec3; 4] =
            std::array::from_fn(|k| rays[k].0 + rays[k].1 * ((a - rays[k].0).dot(n) / facing[k]));
        // These hits and seen_past_cut's (at points inside the rectangle)
        // differ by round-off; the margin covers it many times over.
        let tol = 1e-7 * scene.extent;
        strips.iter().all(|&i| {
            let e = &self.edges[i as usize];
            let (t_dir, len) = axis(e);
            let Some(across) = n.cross(t_dir).try_normalize() else {
                return false;
            };
            let reach = strip_reach(e) + tol;
            let along = hits.map(|x| (x - e.p0).dot(t_dir));
            // |x − P0 − along T| ≥ |(x − P0)·across| for x anywhere.
            let side = hits.map(|x| (x - e.p0).dot(across));
            along.iter().all(|&u| u < -tol)
                || along.iter().all(|&u| u > len + tol)
                || side.iter().all(|&v| v >= reach)
                || side.iter().all(|&v| v <= -reach)
        })
    }

    /// The convex fillets whose strips lie on triangle `tri`, if any.
    fn strips_on(&self, tri: u32) -> Option<&[u32]> {
        let (&lo, &hi) = self
            .starts
            .get(tri as usize)
            .zip(self.starts.get(tri as usize + 1))?;
        (hi > lo).then(|| &self.by_triangle[lo as usize..hi as usize])
    }

    /// Whether a hit on triangle `tri` at distance `t` blocks the ray:
    /// not in the strip of any of its convex fillets, or there the ray
    /// meets that fillet's arc.
    fn counts(&self, tri: u32, origin: DVec3, dir: DVec3, t: f64, reach: f64) -> bool {
        let Some(strips) = self.strips_on(tri) else {
            return true;
        };
        let x = origin + dir * t;
        for &i in strips {
            let e = &self.edges[i as usize];
            if in_strip(e, x) && !meets_arc(e, origin, dir, reach) {
                return false;
            }
        }
        true
    }
}

/// The edge's direction and length.
fn axis(e: &WorldEdge) -> (DVec3, f64) {
    let d = e.p1 - e.p0;
    let len = d.length();
    (d / len.max(1e-300), len)
}

/// Whether face point `x` lies in the strip along edge `e` that its
/// fillet cuts away: within r tan(θ/2) of the sharp edge, beside it.
fn in_strip(e: &WorldEdge, x: DVec3) -> bool {
    let (t_dir, len) = axis(e);
    let off = x - e.p0;
    let along = off.dot(t_dir);
    if along < 0.0 || along > len {
        return false;
    }
    (off - along * t_dir).length() < strip_reach(e)
}

/// How far from the sharp edge [`in_strip`] reaches: the strip's width
/// r tan(θ/2), with SLACK.
fn strip_reach(e: &WorldEdge) -> f64 {
    let half = 0.5 * (e.phi[1] - e.phi[0]);
    e.radius * half.tan() * (1.0 + SLACK) + SLACK * e.radius
}

/// Whether a ray from a point of cove `e` (lifted off it, `origin`) along
/// unit `dir` up to `reach` meets the cove again: a ray into the cove's
/// circle leaves it through the circle's other side, and is shadowed
/// there if that point lies on the arc (the solid between the arc and the
/// sharp corner stands in its way). Asked only of coves.
fn cove_shadows_itself(e: &WorldEdge, origin: DVec3, dir: DVec3, reach: f64) -> bool {
    debug_assert!(e.concave, "a convex fillet never meets its own arc again");
    meets_arc(e, origin, dir, reach)
}

/// Whether the segment from `origin` along unit `dir` up to `reach` meets
/// the fillet of `e`: the cylinder of radius r about its axis
/// P ∓ b r / cos(θ/2) (− convex, + concave), at a normal within its sweep
/// and along the edge.
fn meets_arc(e: &WorldEdge, origin: DVec3, dir: DVec3, reach: f64) -> bool {
    let (t_dir, len) = axis(e);
    let (phi0, phi1) = (e.phi[0], e.phi[1]);
    let half = 0.5 * (phi1 - phi0);
    let normal = |phi: f64| phi.cos() * e.u + phi.sin() * e.w;
    // X = centre ± r N(φ): the normal points out of the cylinder on a
    // convex fillet and into it on a cove.
    let sign = if e.concave { -1.0 } else { 1.0 };
    let centre = e.p0 - sign * normal(phi0 + half) * (e.radius / half.cos().max(1e-6));
    let across = |v: DVec3| v - v.dot(t_dir) * t_dir;
    let (a, b) = (across(dir), across(origin - centre));
    // |b + s a|² = r².
    let (qa, qb, qc) = (a.dot(a), 2.0 * a.dot(b), b.dot(b) - e.radius * e.radius);
    if qa <= 1e-300 {
        return false;
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return false;
    }
    let root = disc.sqrt();
    [(-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)]
        .into_iter()
        .filter(|&s| s > 0.0 && s < reach)
        .any(|s| {
            let y = origin + dir * s;
            let along = (y - e.p0).dot(t_dir);
            let n = sign * across(y - centre) / e.radius;
            // The normal's angle, by whole turns next to the sweep's
            // middle (a sweep may run past ±π).
            let phi = n.dot(e.w).atan2(n.dot(e.u));
            let phi = phi + TAU * ((phi0 + half - phi) / TAU).round();
            let slack = SLACK;
            (-slack * len..=len * (1.0 + slack)).contains(&along)
                && phi >= phi0 - slack
                && phi <= phi1 + slack
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 90° fillet of radius 0.1 along the x axis between the top face
    /// (+y) and the front face (+z) of a block: a ray that crosses the
    /// top face's strip and leaves through the front face's strip misses
    /// the fillet; a ray aimed at the fillet meets it; hits outside the
    /// strips are left to the caller.
    #[test]
    fn strips_and_arc() {
        let e = WorldEdge {
            id: 1,
            p0: DVec3::new(0.0, 0.0, 0.0),
            p1: DVec3::new(1.0, 0.0, 0.0),
            u: DVec3::Y,
            w: DVec3::Z,
            phi: [0.0, std::f64::consts::FRAC_PI_2],
            radius: 0.1,
            concave: false,
            faces: [0, 1],
            material: 0,
            textured_material: None,
            shading: [[DVec3::Y, DVec3::Z]; 2],
        };
        // Top face y = 0 (z < 0), strip z in (−0.1, 0]; front face z = 0.
        assert!(in_strip(&e, DVec3::new(0.5, 0.0, -0.05)));
        assert!(!in_strip(&e, DVec3::new(0.5, 0.0, -0.15)));
        assert!(!in_strip(&e, DVec3::new(1.5, 0.0, -0.05)));
        // Grazing the corner: enters the top face's strip at z = −0.01
        // and leaves through the front face at y = −0.01, its line
        // 0.19/√2 ≈ 0.134 from the fillet's axis ((y, z) = (−0.1, −0.1)),
        // outside its radius.
        let o = DVec3::new(0.5, 0.5, -0.01 - 0.5);
        let d = DVec3::new(0.0, -1.0, 1.0).normalize();
        assert!(
            !meets_arc(&e, o, d, 10.0),
            "a grazing ray passes the fillet"
        );
        // Aimed at the arc's middle from above and in front.
        let target = DVec3::new(0.5, -0.1, -0.1) + 0.1 * DVec3::new(0.0, 1.0, 1.0).normalize();
        let d = DVec3::new(0.0, -1.0, -1.0).normalize();
        let o = target - d * 1.0;
        assert!(meets_arc(&e, o, d, 10.0), "a ray at the arc meets it");
        assert!(!meets_arc(&e, o, d, 0.5), "but not before it reaches it");
    }

    /// The cove of an L bracket (its inside corner, radius 0.1), lit by
    /// suns from every direction: `fillet_lit` against the exact answer in
    /// the bracket's cross-section, where a ray from the cove is blocked
    /// by the cove's own arc (the solid between arc and corner) or by
    /// either inner face beyond its strip. Rays that pass within 0.3 of
    /// the inner faces' far ends (rounded there, and past them open) or
    /// leave the bracket's length are skipped. On the solid bracket a ray
    /// let through its own triangles meets the solid's far side; on the
    /// open sheet of its two inner faces alone (a surface model) nothing
    /// stops it there. With the cove's own triangles ignored, as before,
    /// the sheet had 950 of its 1925 rays wrong (of 964 in shadow).
    #[test]
    fn a_cove_is_shadowed_by_its_own_faces_and_arc() {
        use crate::parts::PartMesh;
        // Profile in (x, y): the inner corner at (1, 1), the floor y = 1
        // out to x = 4, the wall x = 1 up to y = 4; extruded 4 along z.
        let solid = crate::parts::l_bracket(4.0, 4.0, 1.0, 4.0);
        let quad = |c: [[f32; 3]; 4], n: [f32; 3]| PartMesh {
            positions: c.iter().map(|&p| glam::Vec3::from(p)).collect(),
            normals: vec![glam::Vec3::from(n); 4],
            indices: vec![0, 1, 2, 0, 2, 3],
        };
        let mut sheet = quad(
            [
                [1.0, 1.0, 0.0],
                [1.0, 1.0, 4.0],
                [4.0, 1.0, 4.0],
                [4.0, 1.0, 0.0],
            ],
            [0.0, 1.0, 0.0],
        );
        let wall = quad(
            [
                [1.0, 1.0, 0.0],
                [1.0, 4.0, 0.0],
                [1.0, 4.0, 4.0],
                [1.0, 1.0, 4.0],
            ],
            [1.0, 0.0, 0.0],
        );
        sheet.append(&wall, glam::Vec3::ZERO);
        for (name, mesh) in [("solid", solid), ("sheet", sheet)] {
            cove_against_its_cross_section(name, mesh);
        }
    }

    fn cove_against_its_cross_section(name: &str, mesh: crate::parts::PartMesh) {
        use crate::render::face::tests::scene_annotated_with;
        use crate::render::scene::Light;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("l.glb");
        crate::parts::write_scene(&crate::parts::SceneSpec::new(name, mesh), &path).unwrap();
        let options = crate::AnnotateOptions {
            radius: crate::annotate::RadiusSpec::Absolute(0.1),
            ..Default::default()
        };
        let (scene, bvh, _) = scene_annotated_with(&path, 64, 64, Some(&options));
        let occluders = CutAway::new(&scene, &bvh);
        let e = scene.edges.iter().find(|e| e.concave).expect("the cove");
        assert_eq!(scene.edges.iter().filter(|e| e.concave).count(), 1);
        let r = e.radius;
        assert!((r - 0.1).abs() < 1e-6, "radius {r}");
        let (t_dir, len) = axis(e);
        // The cross-section's coordinates: x and y of the profile.
        let (cx, cy) = (1.0 + r, 1.0 + r);
        let exact = |x: DVec3, l: DVec3| -> Option<bool> {
            let (px, py, lx, ly) = (x.x, x.y, l.x, l.y);
            let q = lx * lx + ly * ly;
            let mut blocked = false;
            let mut hits: Vec<f64> = Vec::new();
            // The circle again: |p − c + s l|² = r², p on it.
            if q > 1e-12 {
                let s = -2.0 * ((px - cx) * lx + (py - cy) * ly) / q;
                let (hx, hy) = (px + s * lx, py + s * ly);
                // On the arc: the quarter nearer the corner.
                if s > 1e-9 && hx <= cx + 1e-9 && hy <= cy + 1e-9 {
                    blocked = true;
                    hits.push(s);
                }
            }
            // The floor y = 1 beyond its strip, then the wall x = 1: the
            // same test with x and y swapped (n across the plane, t along).
            for (pn, ln, pt, lt, ct) in [(py, ly, px, lx, cx), (px, lx, py, ly, cy)] {
                if ln < 0.0 {
                    let s = (1.0 - pn) / ln;
                    let h = pt + s * lt;
                    if (ct..=4.0).contains(&h) {
                        blocked = true;
                        hits.push(s);
                    }
                    if (h - 4.0).abs() < 0.3 {
                        return None;
                    }
                }
            }
            // Where the ray meets the section's boundary, it must lie
            // within the bracket's length, away from its ends.
            let along = |s: f64| (x + l * s - e.p0).dot(t_dir);
            if hits.iter().any(|&s| !(0.3..=len - 0.3).contains(&along(s))) {
                return None;
            }
            Some(!blocked)
        };
        let mut rng = crate::test_rng::XorShift::new(0xC0FE_0D15_EA5E_0001);
        let (mut checked, mut lit, mut wrong) = (0, 0, Vec::new());
        for _ in 0..4000 {
            let l = loop {
                let mut c = || 2.0 * rng.unit() - 1.0;
                let v = DVec3::new(c(), c(), c());
                if (0.01..=1.0).contains(&v.length_squared()) {
                    break v.normalize();
                }
            };
            let phi = e.phi[0] + (e.phi[1] - e.phi[0]) * rng.unit();
            let n = phi.cos() * e.u + phi.sin() * e.w;
            let half = 0.5 * (e.phi[1] - e.phi[0]);
            let bis = (e.phi[0] + half).cos() * e.u + (e.phi[0] + half).sin() * e.w;
            let along = len * (0.3 + 0.4 * rng.unit());
            let x = e.p0 + t_dir * along + bis * (r / half.cos()) - r * n;
            if n.dot(l) <= 1e-3 {
                continue;
            }
            let Some(want) = exact(x, l) else {
                continue;
            };
            let sun = Light::Sun {
                direction: -l,
                irradiance: [1.0; 3],
            };
            let got = occluders.fillet_lit(e, x, n, &sun, 1e-7);
            checked += 1;
            lit += usize::from(want);
            if got != want {
                wrong.push((phi, l, want));
            }
        }
        eprintln!("{name}: {checked} rays, {lit} lit, {} wrong", wrong.len());
        assert!(checked > 1000 && lit > 100 && checked - lit > 100);
        assert!(
            wrong.is_empty(),
            "{name}: {:?}",
            &wrong[..wrong.len().min(5)]
        );
    }
}
