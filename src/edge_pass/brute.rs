//! A brute-force edge layer, for tests: every fillet's surface sampled
//! densely in (t, φ), each element shaded with the face pass's BSDF (its
//! specular part) at its own position, and its radiance × projected area
//! spread over the pixels its short stretch along the edge crosses (in
//! proportion to length, so the result does not alias with the element
//! size along the edge). No visibility, so it is the truth only for what
//! a test frames: fillets in full view. No shadows either, but in
//! [`specular_image_shadowed`], where each element casts a shadow ray per
//! light through the bevelled solid, as the edge pass's own rays go
//! ([`CutAway::fillet_lit`]): the truth for the pass's integration of
//! shadow boundaries across and along its fillets.
//! [`specular_image`] does not trim the fillets at vertices, so it is the
//! truth away from corners; [`specular_image_with_corners`] cuts them back
//! as the edge pass does and adds the corner patches' spheres.

use super::cutaway::CutAway;
use crate::render::scene::{Light, Scene, WorldEdge};
use crate::shade::principled::Model;
use glam::DVec3;

/// Grey (R + G + B) specular flux per pixel, with `along` elements per
/// pixel of the edge's screen length and `across` per pixel of the
/// fillet's screen width r θ (at least 4 each way).
pub fn specular_image(scene: &Scene, model: Model, along: f64, across: f64) -> Vec<f64> {
    let untrimmed = vec![[0.0; 2]; scene.edges.len()];
    let square = vec![[None; 2]; scene.edges.len()];
    fillets_image(scene, model, (along, across), (&untrimmed, &square), None)
}

/// [`specular_image`] with every element shadowed from each light that
/// the bevelled solid hides it from (`occluders`, the scene's).
pub fn specular_image_shadowed(
    scene: &Scene,
    model: Model,
    along: f64,
    across: f64,
    occluders: &CutAway,
) -> Vec<f64> {
    let untrimmed = vec![[0.0; 2]; scene.edges.len()];
    let square = vec![[None; 2]; scene.edges.len()];
    fillets_image(
        scene,
        model,
        (along, across),
        (&untrimmed, &square),
        Some(occluders),
    )
}

/// [`specular_image`] with the fillets cut back as the edge pass cuts them
/// and its corner patches added, each sampled densely on its sphere (a
/// saddle on its torus, in its parameters):
/// `across` elements per pixel of the patch's radius on screen each way
/// (at least 16), every one shaded at its own point and its radiance ×
/// projected area added to the pixel it projects into. Like the fillets,
/// without visibility or shadows: the truth for a convex part in full view.
pub fn specular_image_with_corners(
    scene: &Scene,
    model: Model,
    along: f64,
    across: f64,
) -> Vec<f64> {
    let super::splat::EdgeEnds {
        trims,
        mitres,
        corners,
    } = super::splat::trims_and_corners(&scene.edges, scene.extent);
    let mut img = fillets_image(scene, model, (along, across), (&trims, &mitres), None);
    let cam = &scene.camera;
    let w = cam.width;
    for c in &corners {
        let material = scene.materials[c.material as usize];
        let r_px = c.radius * cam.area_scale(c.centre).sqrt();
        let m = ((r_px * across).ceil() as usize).max(16);
        if let Some(s) = &c.saddle {
            // A saddle's parameter rectangle [0, θ] × [0, π/2] in m × m
            // cells (θ/m by π/(2m)), each at its centre, of area
            // dA = r² (2 − cos t) dψ dt.
            let (dpsi, dt) = (s.sweep / m as f64, std::f64::consts::FRAC_PI_2 / m as f64);
            for i in 0..m {
                for j in 0..m {
                    let (psi, t) = ((i as f64 + 0.5) * dpsi, (j as f64 + 0.5) * dt);
                    let (x, n) = (s.point(psi, t), s.normal(psi, t));
                    let Some(((sx, sy), nv, radiance)) =
                        shade_element(scene, &material, model, x, n, &|_| true)
                    else {
                        continue;
                    };
                    let area = cam.area_scale(x) * s.area_element(t) * dpsi * dt * nv;
                    img[sy as usize * w + sx as usize] += radiance * area;
                }
            }
            continue;
        }
        let [a, b, d] = c.normals;
        let flat = (b - a).cross(d - a);
        let flat_area = 0.5 * flat.length();
        let flat_normal = flat.normalize();
        let flat_normal = if flat_normal.dot(a) < 0.0 {
            -flat_normal
        } else {
            flat_normal
        };
        // The m² sub-triangles of a barycentric grid, at their centroids.
        let cell = flat_area / (m * m) as f64;
        for i in 0..m {
            for j in 0..m - i {
                let mut tris = vec![[(i, j), (i + 1, j), (i, j + 1)]];
                if i + j + 1 < m {
                    tris.push([(i + 1, j), (i + 1, j + 1), (i, j + 1)]);
                }
                for t in tris {
                    let (mut u, mut v) = (0.0, 0.0);
                    for (ti, tj) in t {
                        u += ti as f64 / (3 * m) as f64;
                        v += tj as f64 / (3 * m) as f64;
                    }
                    let p = a + (b - a) * u + (d - a) * v;
                    let len = p.length();
                    let n = p / len;
                    let d_omega = cell * flat_normal.dot(p) / (len * len * len);
                    let x = c.centre + if c.concave { -c.radius } else { c.radius } * n;
                    let Some(((sx, sy), nv, radiance)) =
                        shade_element(scene, &material, model, x, n, &|_| true)
                    else {
                        continue;
                    };
                    let area = cam.area_scale(x) * c.radius * c.radius * nv * d_omega;
                    img[sy as usize * w + sx as usize] += radiance * area;
                }
            }
        }
    }
    img
}

/// The fillets' grey specular flux per pixel, each fillet cut back by
/// `trims` (world units at P0 and P1) from its edge's ends, or where an end
/// has a mitre plane (normal m at vertex V), running to it: elements with
/// (X − V)·m > 0 are left out.
/// With `shadows`, each element is lit only by the lights that reach it
/// past the bevelled solid.
fn fillets_image(
    scene: &Scene,
    model: Model,
    (along, across): (f64, f64),
    (trims, mitres): (&[[f64; 2]], &[[Option<super::splat::Mitre>; 2]]),
    shadows: Option<&CutAway>,
) -> Vec<f64> {
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let mut img = vec![0.0f64; w * h];
    let mut pieces = Vec::new();
    for ((e, trim), mitre) in scene.edges.iter().zip(trims).zip(mitres) {
        let material = scene.materials[e.material as usize];
        let (phi0, phi1) = (e.phi[0], e.phi[1]);
        let half = 0.5 * (phi1 - phi0);
        let normal = |p: f64| p.cos() * e.u + p.sin() * e.w;
        let bis = normal(phi0 + half);
        let sign = if e.concave { -1.0 } else { 1.0 };
        let axis = e.p1 - e.p0;
        let (Some(a), Some(b)) = (cam.project(e.p0), cam.project(e.p1)) else {
            continue;
        };
        let len_px = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let r_px = e.radius * cam.scale() / a.2.min(b.2);
        let r_px = match cam.projection {
            crate::render::scene::Projection::Orthographic { .. } => e.radius * cam.scale(),
            _ => r_px,
        };
        let len = axis.length();
        let (mut t_lo, mut t_hi) = (trim[0] / len, 1.0 - trim[1] / len);
        if len <= 0.0 || t_hi <= t_lo {
            continue;
        }
        // A mitred end reaches past the vertex by at most the fillet's
        // reach from the sharp edge (its points lie within r / cos(θ/2) + r
        // of it) over the cosine of the half turn, at most 10°.
        let reach = 1.5 * (e.radius / half.cos() + e.radius) / len;
        if mitre[0].is_some() {
            t_lo -= reach;
        }
        if mitre[1].is_some() {
            t_hi += reach;
        }
        let kept = |x: DVec3| {
            [(e.p0, mitre[0]), (e.p1, mitre[1])]
                .iter()
                .all(|&(v, m)| m.is_none_or(|m| (x - v).dot(m.normal) <= 0.0))
        };
        let len_px = len_px * (t_hi - t_lo);
        let nt = ((len_px * along).ceil() as usize).max(4);
        let nphi = ((r_px * (phi1 - phi0) * across).ceil() as usize).max(4);
        let dt = (t_hi - t_lo) / nt as f64;
        let dphi = (phi1 - phi0) / nphi as f64;
        for i in 0..nt {
            let t = t_lo + (i as f64 + 0.5) * dt;
            for j in 0..nphi {
                let phi = phi0 + (j as f64 + 0.5) * dphi;
                let g = normal(phi);
                let x =
                    e.p0 + axis * t - sign * bis * (e.radius / half.cos()) + sign * e.radius * g;
                if !kept(x) {
                    continue;
                }
                // The shading normal: the same fraction of the turn from the
                // faces' shading normals at t (equal to g between flat faces).
                let n = shading_sweep(e, t, (phi - phi0) / (phi1 - phi0)).unwrap_or(g);
                let eps = 1e-6 * scene.extent;
                let lit = |light: &Light| shadows.is_none_or(|c| c.fillet_lit(e, x, g, light, eps));
                let Some(((sx, sy), _, radiance)) =
                    shade_element(scene, &material, model, x, n, &lit)
                else {
                    continue;
                };
                // Projected area |J a × J b| of the element's two sides.
                let c = cam.to_camera(x);
                let ja = cam.project_vector(c, axis * dt);
                let db = (-phi.sin() * e.u + phi.cos() * e.w) * (e.radius * dphi);
                let jb = cam.project_vector(c, db);
                let area = (ja[0] * jb[1] - ja[1] * jb[0]).abs();
                let (Some(a), Some(b)) = (
                    cam.project(x - axis * (0.5 * dt)),
                    cam.project(x + axis * (0.5 * dt)),
                ) else {
                    continue;
                };
                pieces.clear();
                super::splat::clip_to_pixels([a.0, a.1], [b.0, b.1], w, h, &mut pieces);
                let total: f64 = pieces.iter().map(|p| p.1).sum();
                if total <= 0.0 {
                    img[sy as usize * w + sx as usize] += radiance * area;
                    continue;
                }
                for &(pixel, l) in &pieces {
                    img[pixel as usize] += radiance * area * l / total;
                }
            }
        }
    }
    img
}

/// A surface element at `x` with shading normal `n`, shaded for the brute
/// force: its screen position, N·V and its grey (R + G + B) specular
/// radiance towards the viewer under every light; `None` off screen or
/// facing away.
fn shade_element(
    scene: &Scene,
    material: &crate::shade::principled::Material,
    model: Model,
    x: DVec3,
    n: DVec3,
    lit: &dyn Fn(&Light) -> bool,
) -> Option<((f64, f64), f64, f64)> {
    let cam = &scene.camera;
    let (sx, sy, _) = cam.project(x)?;
    if sx < 0.0 || sy < 0.0 || sx >= cam.width as f64 || sy >= cam.height as f64 {
        return None;
    }
    let v = cam.view_direction(x);
    let nv = n.dot(v);
    if nv <= 0.0 {
        return None;
    }
    let setup = material.setup(model, nv);
    let mut radiance = 0.0;
    for light in scene.lights.iter().filter(|&light| lit(light)) {
        let Some(inc) = light.incident(x) else {
            continue;
        };
        let l = inc.to_light;
        let hv = (l + v).normalize();
        let (_, s) = setup.eval_cos_split(n.dot(l), nv, n.dot(hv), hv.dot(l));
        radiance += (0..3).map(|c| s[c] * inc.irradiance[c]).sum::<f64>();
    }
    Some(((sx, sy), nv, radiance))
}

/// The fillet's shading normal at edge position `t` and a fraction `u` of
/// the turn: `u` of the way from n_A(t) to n_B(t) on their great circle,
/// where n_A, n_B are the faces' shading normals interpolated along the edge
/// (as the edge pass sweeps them).
fn shading_sweep(e: &WorldEdge, t: f64, u: f64) -> Option<DVec3> {
    let su = (e.shading[0][0] * (1.0 - t) + e.shading[1][0] * t).try_normalize()?;
    let sb = (e.shading[0][1] * (1.0 - t) + e.shading[1][1] * t).try_normalize()?;
    let sw = (sb - sb.dot(su) * su).try_normalize()?;
    let theta = sb.dot(sw).atan2(sb.dot(su));
    Some((u * theta).cos() * su + (u * theta).sin() * sw)
}

/// The pixels a comparison with [`specular_image`] keeps: all but those
/// within 2 px of the stretches the edge pass trims off near vertices
/// (trim + 2 r from each endpoint, projected), where the brute force,
/// which does not trim, is not the truth.
pub fn away_from_corners(scene: &Scene) -> Vec<bool> {
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let trims = super::splat::trims(&scene.edges, scene.extent);
    let mut keep = vec![true; w * h];
    for (e, trim) in scene.edges.iter().zip(&trims) {
        for (p, cut) in [(e.p0, trim[0]), (e.p1, trim[1])] {
            let Some((x, y, z)) = cam.project(p) else {
                continue;
            };
            let reach = 2.0 + (cut + 2.0 * e.radius) * cam.scale() / z;
            let (x0, x1) = (
                (x - reach).floor().max(0.0) as usize,
                ((x + reach).ceil() as usize).min(w),
            );
            let (y0, y1) = (
                (y - reach).floor().max(0.0) as usize,
                ((y + reach).ceil() as usize).min(h),
            );
            for py in y0..y1 {
                for px in x0..x1 {
                    let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
                    if dx * dx + dy * dy <= reach * reach {
                        keep[py * w + px] = false;
                    }
                }
            }
        }
    }
    keep
}
