//! Brute-force check of one edge's flux: sample the fillet surface densely
//! in (t, φ), shade each element with the face pass's BSDF, and add its
//! radiance times its projected area to the pixel it lands in. Prints the
//! column sums over a pixel window, for comparison with the edge layer.
//!
//!     cargo run --release --example probe_edge -- SCENE.glb W H X0 X1 Y0 Y1

use edgeflux::render::scene::{build, CameraChoice};
use edgeflux::shade::principled::Model;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let loaded = edgeflux::load(std::path::Path::new(&a[1]), &Default::default()).unwrap();
    let (w, h): (usize, usize) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    let win: Vec<usize> = a[4..8].iter().map(|s| s.parse().unwrap()).collect();
    let stored = edgeflux::stored::read_stored(&loaded.document)
        .unwrap()
        .unwrap();
    let scene = build(&loaded, Some(&stored), &CameraChoice::First, w, h).unwrap();
    let cam = &scene.camera;
    let mut img = vec![0.0f64; w * h];
    for e in &scene.edges {
        let material = scene.materials[e.material as usize];
        let (phi0, phi1) = (e.phi[0], e.phi[1]);
        let half = 0.5 * (phi1 - phi0);
        let n = |p: f64| p.cos() * e.u + p.sin() * e.w;
        let bis = n(phi0 + half);
        let sign = if e.concave { -1.0 } else { 1.0 };
        let axis = e.p1 - e.p0;
        let (nt, np) = (4000, 2000);
        let dt = 1.0 / nt as f64;
        let mut per_t = vec![0.0f64; nt];
        let dphi = (phi1 - phi0) / np as f64;
        for i in 0..nt {
            let t = (i as f64 + 0.5) * dt;
            for j in 0..np {
                let phi = phi0 + (j as f64 + 0.5) * dphi;
                let nn = n(phi);
                let x =
                    e.p0 + axis * t - sign * bis * (e.radius / half.cos()) + sign * e.radius * nn;
                let Some((sx, sy, _)) = cam.project(x) else {
                    continue;
                };
                let (px, py) = (sx.floor() as i64, sy.floor() as i64);
                if px < win[0] as i64
                    || px > win[1] as i64
                    || py < win[2] as i64
                    || py > win[3] as i64
                {
                    continue;
                }
                let xm =
                    e.p0 + axis * t - sign * bis * (e.radius / half.cos()) + sign * e.radius * bis;
                let xl = if std::env::var_os("EF_MIDV").is_some() {
                    xm
                } else {
                    x
                };
                let v = cam.view_direction(xl);
                let nv = nn.dot(v);
                if nv <= 0.0 {
                    continue;
                }
                let setup = material.setup(Model::Principled, nv);
                let mut rad = 0.0;
                for light in &scene.lights {
                    let Some(inc) = light.incident(xl) else {
                        continue;
                    };
                    let l = inc.to_light;
                    let hv = (l + v).normalize();
                    let (_, s) = setup.eval_cos_split(nn.dot(l), nv, nn.dot(hv), hv.dot(l));
                    rad += s
                        .iter()
                        .zip(inc.irradiance)
                        .map(|(a, b)| a * b)
                        .sum::<f64>();
                }
                // Projected area: |J a × J b| for the element's two sides.
                let c = cam.to_camera(x);
                let ja = cam.project_vector(c, axis * dt);
                let db = (-phi.sin() * e.u + phi.cos() * e.w) * (e.radius * dphi);
                let jb = cam.project_vector(c, db);
                let area = (ja[0] * jb[1] - ja[1] * jb[0]).abs();
                img[py as usize * w + px as usize] += rad * area;
                per_t[i] += rad * area;
            }
        }
        if e.id == 8 {
            for i in (0..nt).step_by(175) {
                let t = (i as f64 + 0.5) * dt;
                let mid = e.p0 + axis * t;
                let (Some(a), Some(b)) = (cam.project(mid), cam.project(mid + axis * dt)) else {
                    continue;
                };
                let l = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                if a.0 > 75.0 && a.0 < 100.0 {
                    println!(
                        "t {t:.4} x {:.2} y {:.2} flux/px {:.4}",
                        a.0,
                        a.1,
                        per_t[i] / l
                    );
                }
            }
        }
    }
    for x in (win[0]..=win[1]).step_by(2) {
        let s: f64 = (win[2]..=win[3]).map(|y| img[y * w + x]).sum();
        println!("{x} {s:.3}");
    }
    for y in win[2]..=win[3] {
        let row: Vec<String> = (win[0]..=win[1])
            .map(|x| format!("{:5.2}", img[y * w + x]))
            .collect();
        println!("row {y}: {}", row.join(" "));
    }
}
