//! Brute-force reference for the edge pass: sample every fillet's surface
//! densely in (t, φ), shade each element with the face pass's BSDF (its
//! specular part, as the edge layer), and add radiance × projected area to
//! the pixel the element lands in. No visibility or shadow tests, and the
//! fillets are not trimmed at corners: use it on a window of a convex part
//! away from corners. Prints the window's pixels.
//!
//!     cargo run --release --example probe_edge -- SCENE.glb W H X0 X1 Y0 Y1

use edgeflux::render::scene::{build, CameraChoice};
use edgeflux::shade::principled::Model;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 8 {
        eprintln!("usage: probe_edge SCENE.glb W H X0 X1 Y0 Y1");
        std::process::exit(2);
    }
    let loaded = edgeflux::load(std::path::Path::new(&a[1]), &Default::default()).unwrap();
    let (w, h): (usize, usize) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    let win: Vec<usize> = a[4..8].iter().map(|s| s.parse().unwrap()).collect();
    let stored = edgeflux::stored::read_stored(&loaded.document)
        .unwrap()
        .expect("an annotated scene");
    let scene = build(&loaded, Some(&stored), &CameraChoice::First, w, h).unwrap();
    let img = edgeflux::edge_pass::brute::specular_image(&scene, Model::Principled, 40.0, 100.0);
    for y in win[2]..=win[3] {
        let row: Vec<String> = (win[0]..=win[1])
            .map(|x| format!("{:6.3}", img[y * w + x]))
            .collect();
        println!("{y:4}: {}", row.join(" "));
    }
}
