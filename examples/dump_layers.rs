//! Our edge layer and the brute-force surface integral of the fillets (no
//! visibility, no shadows, no trimming) as raw little-endian f32 grey
//! images, W×H row-major, for side-by-side study with a Cycles reference.
//!     cargo run --release --example dump_layers -- SCENE.glb W H OUT_PREFIX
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
    std::fs::write(format!("{}.ours.f32", a[4]), ours).unwrap();
    std::fs::write(format!("{}.brute.f32", a[4]), brute).unwrap();
}
