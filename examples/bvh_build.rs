//! Time the builds a render does around its passes over one file's
//! scene, the world-space scene (`render::scene::build`), the
//! shadow-ray BVH and the edge pass's trims and corner patches
//! (`edge_pass::splat::trims_and_corners`), five times each, and print
//! each and the medians:
//!   cargo run --release --example bvh_build -- SCENE.glb
use std::time::Instant;

use edgeflux::render::bvh::Bvh;
use edgeflux::render::scene::{build, CameraChoice};

/// Five runs of `run`: their times in seconds, and the median.
fn five(mut run: impl FnMut()) -> (Vec<f64>, f64) {
    let seconds: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            run();
            t.elapsed().as_secs_f64()
        })
        .collect();
    let mut sorted = seconds.clone();
    sorted.sort_by(f64::total_cmp);
    (seconds, sorted[2])
}

fn main() {
    let file = std::env::args().nth(1).expect("usage: bvh_build SCENE.glb");
    let loaded = edgeflux::load(file.as_ref(), &Default::default()).expect("load");
    let stored = edgeflux::stored::read_stored(&loaded.document).expect("annotation");
    let scene_of = || build(&loaded, stored.as_deref(), &CameraChoice::First, 64, 64);
    let (scene_seconds, scene_median) = five(|| {
        std::hint::black_box(scene_of().expect("scene"));
    });
    let scene = scene_of().expect("scene");
    let (seconds, median) = five(|| {
        std::hint::black_box(Bvh::build(&scene.positions, &scene.triangles));
    });
    println!(
        "{} triangles, {} edges",
        scene.triangles.len(),
        scene.edges.len()
    );
    println!("scene build: {scene_seconds:.3?}, median {scene_median:.3} s");
    let (trim_seconds, trim_median) = five(|| {
        std::hint::black_box(edgeflux::edge_pass::splat::trims_and_corners(
            &scene.edges,
            scene.extent,
        ));
    });
    println!("BVH build: {seconds:.3?}");
    println!("median {median:.3} s");
    println!("trims and corners: {trim_seconds:.3?}, median {trim_median:.3} s");
}
