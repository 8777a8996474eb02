//! The projected fillet radius, in pixels, of every annotated edge in view:
//! its distribution (min, median, max) decides whether a scene's fillets
//! are sub-pixel.   cargo run --release --example fillet_pixels -- SCENE.glb W H
use edgeflux::render::scene::{build, CameraChoice};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 4 {
        eprintln!("usage: fillet_pixels SCENE.glb W H");
        std::process::exit(2);
    }
    let loaded = edgeflux::load(std::path::Path::new(&a[1]), &Default::default()).unwrap();
    let (w, h): (usize, usize) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    let stored = edgeflux::stored::read_stored(&loaded.document)
        .unwrap()
        .unwrap();
    let scene = build(&loaded, Some(&stored), &CameraChoice::First, w, h).unwrap();
    let mut r: Vec<f64> = scene
        .edges
        .iter()
        .filter_map(|e| {
            let mid = 0.5 * (e.p0 + e.p1);
            let (x0, y0, _) = scene.camera.project(mid)?;
            let (x1, y1, _) = scene.camera.project(mid + e.u * e.radius)?;
            let inside = (0.0..w as f64).contains(&x0) && (0.0..h as f64).contains(&y0);
            inside.then(|| (x1 - x0).hypot(y1 - y0).max(1e-12))
        })
        .collect();
    r.sort_by(f64::total_cmp);
    if r.is_empty() {
        println!("no annotated edge in view");
        return;
    }
    println!(
        "{} edges in view: fillet radius min {:.3} px, median {:.3} px, max {:.3} px",
        r.len(),
        r[0],
        r[r.len() / 2],
        r[r.len() - 1]
    );
}
