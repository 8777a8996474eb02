//! Largest per-pixel differences between the edge layer and the brute-force
//! surface integral, away from corners. With OUT_PREFIX, also writes both
//! whole images as raw little-endian f32 grey (R + G + B), W×H row-major, to
//! OUT_PREFIX.ours.f32 and OUT_PREFIX.brute.f32, for study beside a Cycles
//! reference.   cargo run --release --example probe_diff -- SCENE.glb W H [OUT_PREFIX]
use edgeflux::render::scene::{build, CameraChoice};
use edgeflux::render::{render, RenderOptions};
use edgeflux::shade::principled::Model;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let loaded = edgeflux::load(std::path::Path::new(&a[1]), &Default::default()).unwrap();
    let (w, h): (usize, usize) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    let opts = RenderOptions {
        width: w,
        height: h,
        quiet: true,
        ..Default::default()
    };
    let frame = render(&loaded, &opts).unwrap();
    let stored = edgeflux::stored::read_stored(&loaded.document)
        .unwrap()
        .unwrap();
    let scene = build(&loaded, Some(&stored), &CameraChoice::First, w, h).unwrap();
    let truth = edgeflux::edge_pass::brute::specular_image(&scene, Model::Principled, 40.0, 100.0);
    if let Some(prefix) = a.get(4) {
        let ours: Vec<u8> = frame
            .edge
            .radiance
            .iter()
            .flat_map(|p| (p[0] + p[1] + p[2]).to_le_bytes())
            .collect();
        let brute: Vec<u8> = truth
            .iter()
            .flat_map(|v| (*v as f32).to_le_bytes())
            .collect();
        std::fs::write(format!("{prefix}.ours.f32"), ours).unwrap();
        std::fs::write(format!("{prefix}.brute.f32"), brute).unwrap();
    }
    let keep = edgeflux::edge_pass::brute::away_from_corners(&scene);
    let mut d: Vec<(f64, usize)> = (0..w * h)
        .filter(|&i| keep[i])
        .map(|i| {
            let p = frame.edge.radiance[i];
            ((p[0] + p[1] + p[2]) as f64 - truth[i], i)
        })
        .collect();
    d.sort_by(|x, y| y.0.abs().total_cmp(&x.0.abs()));
    for &(v, i) in d.iter().take(25) {
        let p = frame.edge.radiance[i];
        println!(
            "({}, {}) ours {:.3} truth {:.3} diff {v:+.3}",
            i % w,
            i / w,
            p[0] + p[1] + p[2],
            truth[i]
        );
    }
}
