//! Time the shadow-ray BVH's build over one file's scene, five times, and
//! print each and the median:
//!   cargo run --release --example bvh_build -- SCENE.glb
use std::time::Instant;

use edgeflux::render::bvh::Bvh;
use edgeflux::render::scene::{build, CameraChoice};

fn main() {
    let file = std::env::args().nth(1).expect("usage: bvh_build SCENE.glb");
    let loaded = edgeflux::load(file.as_ref(), &Default::default()).expect("load");
    let stored = edgeflux::stored::read_stored(&loaded.document).expect("annotation");
    let scene = build(&loaded, stored.as_deref(), &CameraChoice::First, 64, 64).expect("scene");
    let mut seconds: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            let bvh = Bvh::build(&scene.positions, &scene.triangles);
            let s = t.elapsed().as_secs_f64();
            std::hint::black_box(&bvh);
            s
        })
        .collect();
    println!("{} triangles: {seconds:.3?}", scene.triangles.len());
    seconds.sort_by(f64::total_cmp);
    println!("median {:.3} s", seconds[2]);
}
