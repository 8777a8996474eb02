//! Time each stage of `annotate` on one file: cargo run --release --example phases FILE
use std::time::Instant;

use edgeflux::annotate::{AnnotateOptions, RadiusSpec};

fn main() {
    let file = std::env::args().nth(1).expect("usage: phases FILE");
    let t = Instant::now();
    let loaded = edgeflux::load(
        file.as_ref(),
        &edgeflux::ReadOptions {
            normals: false,
            ..Default::default()
        },
    )
    .expect("load");
    let t_load = t.elapsed();
    let m = &loaded.meshes[0];
    let t = Instant::now();
    let w = edgeflux::weld::weld(&m.positions, 1e-6);
    let t_weld = t.elapsed();
    let tris: Vec<[u32; 3]> = m
        .triangles
        .iter()
        .map(|t| t.map(|v| w.remap[v as usize]))
        .collect();
    let t = Instant::now();
    let d = edgeflux::edges::detect(w.positions, tris, &Default::default());
    let t_detect = t.elapsed();
    let t = Instant::now();
    let fits: f64 = d
        .edges
        .iter()
        .map(|e| edgeflux::fillet::fit(&d.topology, e, 0.005).radius)
        .sum();
    let t_fit = t.elapsed();
    let options = AnnotateOptions {
        radius: RadiusSpec::Absolute(0.005),
        ..Default::default()
    };
    let t = Instant::now();
    let a = edgeflux::annotate(&loaded, &options).expect("annotate");
    let t_annotate = t.elapsed();
    let out_path = std::env::temp_dir().join("edgeflux_phases_out.glb");
    let t = Instant::now();
    let out = edgeflux::write::build(&loaded.document, &a, out_path.as_path()).expect("build");
    let t_build = t.elapsed();
    let t = Instant::now();
    edgeflux::write::write_pieces_atomic(out_path.as_path(), &out.main).expect("write");
    let t_write = t.elapsed();
    println!("load {t_load:?} weld {t_weld:?} detect {t_detect:?} fit {t_fit:?} ({fits:.1}) | annotate {t_annotate:?} build {t_build:?} write {t_write:?}");
}
