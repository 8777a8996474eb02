//! The saddle corner patches of an annotated scene (`corner::Saddle`), one
//! line each in its world frame (glTF's, metres): the cove's axis point A
//! at the ball centres' depth, the face normal n_F, the frame n1 and w,
//! the sweep θ, the radius and the vertex, as JSON. The Blender harness's
//! `saddle_deviation.py` reads these lines to measure how far Blender's
//! own patch lies from each torus.
//!
//!     cargo run --release --example probe_saddles -- SCENE.glb > saddles.jsonl

use edgeflux::edge_pass::{corner::find_corners, splat};
use edgeflux::render::scene::{build, CameraChoice};

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: probe_saddles SCENE.glb");
        std::process::exit(2);
    };
    let loaded =
        edgeflux::load(std::path::Path::new(&path), &Default::default()).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(1)
        });
    let stored = match edgeflux::stored::read_stored(&loaded.document) {
        Ok(Some(s)) => s,
        _ => {
            eprintln!("error: {path}: not an annotated scene (run edgeflux annotate)");
            std::process::exit(1)
        }
    };
    let scene = build(&loaded, Some(&stored), &CameraChoice::First, 64, 48).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let ends = splat::ends_by_vertex(&scene.edges, scene.extent);
    let v = |x: glam::DVec3| [x.x, x.y, x.z];
    for c in find_corners(&scene.edges, &ends) {
        if let Some(s) = c.saddle {
            let line = serde_json::json!({
                "axis": v(s.axis), "up": v(s.up), "start": v(s.start), "across": v(s.across),
                "sweep": s.sweep, "radius": s.radius, "vertex": v(c.vertex),
            });
            println!("{line}");
        }
    }
}
