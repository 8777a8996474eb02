//! Procedural CAD-like parts: the fixtures with known answers and the
//! benchmark meshes.
//!
//! Parts are tessellated the way CAD exporters do it: each planar face and
//! each sharp side wall has its own vertices (split at feature seams), while
//! smooth walls (a hole, a shaft) share vertices with averaged normals.
//! Planar caps with holes are triangulated with spade's constrained Delaunay
//! triangulation.

mod fixtures;
pub mod scene;

pub use fixtures::{
    boss_and_pocket_scene, comparison_scenes, demo_scene, fixture_scenes, write_comparison_scenes,
    write_fixtures,
};

pub use scene::{write_scene, Light, SceneSpec};

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// A triangle mesh with per-vertex normals.
#[derive(Clone, Debug, Default)]
pub struct PartMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub indices: Vec<u32>,
}

impl PartMesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Append `other`, moved by `offset`.
    pub fn append(&mut self, other: &PartMesh, offset: Vec3) {
        let base = self.positions.len() as u32;
        self.positions
            .extend(other.positions.iter().map(|&p| p + offset));
        self.normals.extend_from_slice(&other.normals);
        self.indices.extend(other.indices.iter().map(|&i| i + base));
    }

    /// This mesh turned by `rotation` about the origin.
    pub fn rotated(&self, rotation: glam::Quat) -> PartMesh {
        PartMesh {
            positions: self.positions.iter().map(|&p| rotation * p).collect(),
            normals: self.normals.iter().map(|&n| rotation * n).collect(),
            indices: self.indices.clone(),
        }
    }

    fn vertex(&mut self, p: Vec3, n: Vec3) -> u32 {
        self.positions.push(p);
        self.normals.push(n);
        self.positions.len() as u32 - 1
    }

    /// A planar polygon with holes at height `z`, facing +z or −z.
    fn cap(&mut self, outer: &[Vec2], holes: &[Vec<Vec2>], z: f32, up: bool) {
        let normal = if up { Vec3::Z } else { -Vec3::Z };
        let (points, triangles) = triangulate_with_holes(outer, holes);
        let base = self.positions.len() as u32;
        for p in &points {
            self.vertex(p.extend(z), normal);
        }
        for t in triangles {
            let t = if up { t } else { [t[0], t[2], t[1]] };
            self.indices.extend(t.map(|i| i + base));
        }
    }

    /// The side wall of a closed profile loop extruded from z0 to z1.
    /// Corners turning more than `smooth_deg` get split vertices (a sharp
    /// seam); gentler ones share vertices with averaged normals.
    /// `outward` says whether the loop's outside is the wall's front (true
    /// for the outer loop, false for a hole).
    fn wall(&mut self, profile: &[Vec2], z0: f32, z1: f32, outward: bool, smooth_deg: f32) {
        let n = profile.len();
        let ccw = signed_area(profile) > 0.0;
        // Outward normal of segment i (from p[i] to p[i+1]).
        let seg_normal = |i: usize| {
            let d = profile[(i + 1) % n] - profile[i];
            let right = Vec2::new(d.y, -d.x).normalize();
            let out = if ccw { right } else { -right };
            if outward {
                out
            } else {
                -out
            }
        };
        let smooth = smooth_deg.to_radians().cos();
        for i in 0..n {
            let here = seg_normal(i);
            let blend = |neighbour: Vec2| {
                if here.dot(neighbour) >= smooth {
                    (here + neighbour).normalize()
                } else {
                    here
                }
            };
            let na = blend(seg_normal((i + n - 1) % n)).extend(0.0);
            let nb = blend(seg_normal((i + 1) % n)).extend(0.0);
            let a = profile[i];
            let b = profile[(i + 1) % n];
            let v = [
                self.vertex(a.extend(z0), na),
                self.vertex(b.extend(z0), nb),
                self.vertex(b.extend(z1), nb),
                self.vertex(a.extend(z1), na),
            ];
            // Wind so the front faces the wall's normal.
            let facing = (b - a).extend(0.0).cross(Vec3::Z).dot(here.extend(0.0)) > 0.0;
            if facing {
                self.indices.extend([v[0], v[1], v[2], v[0], v[2], v[3]]);
            } else {
                self.indices.extend([v[0], v[2], v[1], v[0], v[3], v[2]]);
            }
        }
    }
}

fn signed_area(p: &[Vec2]) -> f32 {
    let n = p.len();
    (0..n).map(|i| p[i].perp_dot(p[(i + 1) % n])).sum::<f32>() / 2.0
}

fn point_in_polygon(p: Vec2, poly: &[Vec2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

/// Constrained Delaunay triangulation of a polygon with holes. Returns the
/// points (outer loop first, then each hole) and counter-clockwise triangles
/// that lie inside the outer loop and outside every hole.
pub fn triangulate_with_holes(outer: &[Vec2], holes: &[Vec<Vec2>]) -> (Vec<Vec2>, Vec<[u32; 3]>) {
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut points = Vec::new();
    let mut handle_to_point = std::collections::HashMap::new();
    for lp in std::iter::once(outer).chain(holes.iter().map(Vec::as_slice)) {
        let mut handles = Vec::new();
        for &p in lp {
            let h = cdt
                .insert(Point2::new(p.x as f64, p.y as f64))
                .expect("profile points are finite");
            handle_to_point.entry(h.index()).or_insert_with(|| {
                points.push(p);
                points.len() as u32 - 1
            });
            handles.push(h);
        }
        for i in 0..handles.len() {
            cdt.add_constraint(handles[i], handles[(i + 1) % handles.len()]);
        }
    }
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        let v = face.vertices();
        let c = v.iter().fold(Vec2::ZERO, |acc, v| {
            let p = v.position();
            acc + Vec2::new(p.x as f32, p.y as f32)
        }) / 3.0;
        if point_in_polygon(c, outer) && !holes.iter().any(|h| point_in_polygon(c, h)) {
            triangles.push(v.map(|v| handle_to_point[&v.fix().index()]));
        }
    }
    (points, triangles)
}

/// A closed profile (with holes) extruded along z from 0 to `depth`.
pub fn extrude(outer: &[Vec2], holes: &[Vec<Vec2>], depth: f32, smooth_deg: f32) -> PartMesh {
    let mut m = PartMesh::default();
    m.cap(outer, holes, depth, true);
    m.cap(outer, holes, 0.0, false);
    m.wall(outer, 0.0, depth, true, smooth_deg);
    for h in holes {
        m.wall(h, 0.0, depth, false, smooth_deg);
    }
    m
}

/// A circle of `segments` points, counter-clockwise.
pub fn circle(center: Vec2, radius: f32, segments: usize) -> Vec<Vec2> {
    (0..segments)
        .map(|i| center + radius * Vec2::from_angle(TAU * i as f32 / segments as f32))
        .collect()
}

/// Smooth-wall threshold used when tessellating: seams below it share
/// normals, as a CAD exporter's smooth surfaces do.
const SMOOTH_DEG: f32 = 30.0;

/// An axis-aligned box with corners at the origin and `size`. Six planar
/// faces, 12 convex 90° edges.
pub fn box_part(size: Vec3) -> PartMesh {
    let outer = [
        Vec2::ZERO,
        Vec2::new(size.x, 0.0),
        Vec2::new(size.x, size.y),
        Vec2::new(0.0, size.y),
    ];
    extrude(&outer, &[], size.z, SMOOTH_DEG)
}

/// An L-shaped bracket: an L profile extruded. 17 convex edges and one
/// concave (the inside corner).
pub fn l_bracket(width: f32, height: f32, thickness: f32, depth: f32) -> PartMesh {
    let outer = [
        Vec2::ZERO,
        Vec2::new(width, 0.0),
        Vec2::new(width, thickness),
        Vec2::new(thickness, thickness),
        Vec2::new(thickness, height),
        Vec2::new(0.0, height),
    ];
    extrude(&outer, &[], depth, SMOOTH_DEG)
}

/// A hexagonal nut (across-flats `flats`) with a round hole of `hole_radius`
/// tessellated in `segments`: the hole wall is smooth at 30°, its rims are
/// convex 90° edges, and the six outer corners are 60° edges.
pub fn hex_nut(flats: f32, hole_radius: f32, thickness: f32, segments: usize) -> PartMesh {
    let corner = flats / 2.0 / (PI / 6.0).cos();
    let outer: Vec<Vec2> = (0..6)
        .map(|i| corner * Vec2::from_angle(PI / 6.0 + i as f32 * PI / 3.0))
        .collect();
    let hole = circle(Vec2::ZERO, hole_radius, segments);
    extrude(&outer, &[hole], thickness, SMOOTH_DEG)
}

/// A hexagonal prism (across-flats `flats`, height `height` along z): six
/// 60° side edges and twelve 90° rims.
pub fn hex_prism(flats: f32, height: f32) -> PartMesh {
    let corner = flats / 2.0 / (PI / 6.0).cos();
    let outer: Vec<Vec2> = (0..6)
        .map(|i| corner * Vec2::from_angle(PI / 6.0 + i as f32 * PI / 3.0))
        .collect();
    extrude(&outer, &[], height, SMOOTH_DEG)
}

/// A prism (height `height` along z, flat-shaded) whose side edges turn
/// by `turn_deg`: a regular polygon of 360°/`turn_deg` sides about a
/// circle of radius 0.5 up to 130°, beyond it an isosceles triangle whose
/// apex turns by `turn_deg` (its base corners by less). Its rims turn by
/// 90°.
pub fn turning_prism(turn_deg: f32, height: f32) -> PartMesh {
    let profile = if turn_deg < 130.0 {
        let n = (360.0 / turn_deg).round() as usize;
        circle(Vec2::ZERO, 0.5, n)
    } else {
        let half = (180.0 - turn_deg).to_radians() / 2.0;
        vec![
            Vec2::new(0.0, 0.6),
            Vec2::new(-0.9 * half.tan(), -0.3),
            Vec2::new(0.9 * half.tan(), -0.3),
        ]
    };
    extrude(&profile, &[], height, 0.0)
}

/// A rectangular plate with round holes at the given centres.
pub fn plate_with_holes(
    size: Vec2,
    thickness: f32,
    holes: &[(Vec2, f32)],
    segments: usize,
) -> PartMesh {
    let outer = [
        Vec2::ZERO,
        Vec2::new(size.x, 0.0),
        size,
        Vec2::new(0.0, size.y),
    ];
    let holes: Vec<Vec<Vec2>> = holes.iter().map(|&(c, r)| circle(c, r, segments)).collect();
    extrude(&outer, &holes, thickness, SMOOTH_DEG)
}

/// A rectangular plate (`size` × `thickness`) with a square boss of side
/// `side` and height `height` on its top at `boss`, and a square pocket of
/// the same side and depth `height` at `pocket`: every kind of corner
/// where three 90° fillets meet. The plate's and boss's outer corners
/// have three convex edges; the boss's foot two concave and one convex;
/// the pocket's rim two convex and one concave; its floor three concave.
pub fn plate_with_boss_and_pocket(
    size: Vec2,
    thickness: f32,
    side: f32,
    height: f32,
    boss: Vec2,
    pocket: Vec2,
) -> PartMesh {
    let square = |at: Vec2| {
        let h = 0.5 * side;
        vec![
            at + Vec2::new(-h, -h),
            at + Vec2::new(h, -h),
            at + Vec2::new(h, h),
            at + Vec2::new(-h, h),
        ]
    };
    let outer = [
        Vec2::ZERO,
        Vec2::new(size.x, 0.0),
        size,
        Vec2::new(0.0, size.y),
    ];
    let (boss, pocket) = (square(boss), square(pocket));
    let mut m = PartMesh::default();
    m.cap(&outer, &[boss.clone(), pocket.clone()], thickness, true);
    m.cap(&outer, &[], 0.0, false);
    m.wall(&outer, 0.0, thickness, true, SMOOTH_DEG);
    m.wall(&boss, thickness, thickness + height, true, SMOOTH_DEG);
    m.cap(&boss, &[], thickness + height, true);
    m.wall(&pocket, thickness - height, thickness, false, SMOOTH_DEG);
    m.cap(&pocket, &[], thickness - height, true);
    m
}

/// A stepped round shaft along +z: `steps` are (radius, length) from the
/// bottom. Smooth cylindrical sides, convex rims, concave step corners.
pub fn stepped_shaft(steps: &[(f32, f32)], segments: usize) -> PartMesh {
    let mut m = PartMesh::default();
    let mut z = 0.0;
    for (k, &(radius, length)) in steps.iter().enumerate() {
        let ring = circle(Vec2::ZERO, radius, segments);
        m.wall(&ring, z, z + length, true, SMOOTH_DEG);
        // The face below this step: a disc at the bottom, else an annulus
        // (when this step is narrower, the previous step's top shows).
        let below = if k == 0 { None } else { Some(steps[k - 1].0) };
        match below {
            None => m.cap(&ring, &[], z, false),
            Some(r) if r > radius => m.cap(
                &circle(Vec2::ZERO, r, segments),
                std::slice::from_ref(&ring),
                z,
                true,
            ),
            Some(r) if r < radius => m.cap(&ring, &[circle(Vec2::ZERO, r, segments)], z, false),
            _ => {}
        }
        z += length;
    }
    if let Some(&(radius, _)) = steps.last() {
        m.cap(&circle(Vec2::ZERO, radius, segments), &[], z, true);
    }
    m
}

/// A spur gear: `teeth` involute teeth of module `module`, face width
/// `width`, with a round bore. Each flank is sampled in `flank_points`.
pub fn spur_gear(
    teeth: usize,
    module: f32,
    width: f32,
    bore: f32,
    flank_points: usize,
) -> PartMesh {
    let z = teeth as f32;
    let pitch = module * z / 2.0;
    let base = pitch * (20f32.to_radians()).cos();
    let tip = pitch + module;
    let root = (pitch - 1.25 * module).max(bore * 1.2);
    // Involute of the base circle: r(t) = base·√(1 + t²), angle inv(t) = t − atan t.
    let t_tip = ((tip / base).powi(2) - 1.0).sqrt();
    let inv = |t: f32| t - t.atan();
    let t_pitch = ((pitch / base).powi(2) - 1.0).max(0.0).sqrt();
    // Half tooth angle at the base circle: half the pitch-circle tooth
    // thickness (π/2z) plus the involute's angle at the pitch circle.
    let half_base = PI / (2.0 * z) + inv(t_pitch);
    let mut outer = Vec::new();
    for k in 0..teeth {
        let centre = TAU * k as f32 / z;
        let start = root.max(base);
        let t_start = ((start / base).powi(2) - 1.0).max(0.0).sqrt();
        let flank = |s: f32| {
            let t = t_start + (t_tip - t_start) * s;
            (base * (1.0 + t * t).sqrt(), inv(t))
        };
        // Root point before the rising flank.
        outer.push(root * Vec2::from_angle(centre - half_base - PI / (2.0 * z) * 0.6));
        for i in 0..flank_points {
            let (r, a) = flank(i as f32 / (flank_points - 1) as f32);
            outer.push(r * Vec2::from_angle(centre - half_base + a));
        }
        for i in (0..flank_points).rev() {
            let (r, a) = flank(i as f32 / (flank_points - 1) as f32);
            outer.push(r * Vec2::from_angle(centre + half_base - a));
        }
        outer.push(root * Vec2::from_angle(centre + half_base + PI / (2.0 * z) * 0.6));
    }
    let hole = circle(Vec2::ZERO, bore, 48);
    extrude(&outer, &[hole], width, SMOOTH_DEG)
}

/// A benchmark assembly of about `target_triangles` triangles: a grid of
/// spur gears and hex nuts in one mesh (each part's vertices split as a CAD
/// export would).
pub fn assembly(target_triangles: usize) -> PartMesh {
    let gear = spur_gear(24, 0.1, 0.4, 0.3, 6);
    let nut = hex_nut(1.0, 0.3, 0.4, 48);
    let mut m = PartMesh::default();
    let mut k = 0usize;
    while m.triangle_count() < target_triangles {
        let (x, y) = ((k % 32) as f32, (k / 32) as f32);
        let offset = Vec3::new(x * 3.2, y * 3.2, 0.0);
        if k % 2 == 0 {
            m.append(&gear, offset);
        } else {
            m.append(&nut, offset);
        }
        k += 1;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cap_with_hole_covers_the_right_area() {
        let outer = [
            Vec2::ZERO,
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(0.0, 2.0),
        ];
        let hole = circle(Vec2::splat(1.0), 0.5, 64);
        let (p, t) = triangulate_with_holes(&outer, std::slice::from_ref(&hole));
        let area: f32 = t
            .iter()
            .map(|t| {
                (p[t[1] as usize] - p[t[0] as usize]).perp_dot(p[t[2] as usize] - p[t[0] as usize])
                    / 2.0
            })
            .sum();
        let expected = 4.0 - signed_area(&hole);
        assert!((area - expected).abs() < 1e-4, "{area} vs {expected}");
        assert!(t.iter().all(|t| (p[t[1] as usize] - p[t[0] as usize])
            .perp_dot(p[t[2] as usize] - p[t[0] as usize])
            > 0.0));
    }
}
