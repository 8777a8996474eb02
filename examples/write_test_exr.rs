//! Write a small multi-layer EXR with layers face, edge (with A) and
//! composite, for trying readers: cargo run --example write_test_exr OUT.exr
use edgeflux::compare::{write_layers, Rgb};

fn main() {
    let out = std::env::args()
        .nth(1)
        .expect("usage: write_test_exr OUT.exr");
    let mut face = Rgb::new(64, 48);
    let mut edge = Rgb::new(64, 48);
    for (i, p) in face.pixels.iter_mut().enumerate() {
        *p = [(i % 64) as f32 / 64.0, 0.2, 0.3];
    }
    for y in 0..48 {
        edge.pixels[y * 64 + 32] = [2.0, 2.0, 2.0];
    }
    let mut composite = face.clone();
    for (c, e) in composite.pixels.iter_mut().zip(&edge.pixels) {
        for k in 0..3 {
            c[k] += e[k];
        }
    }
    let alpha: Vec<f32> = edge
        .pixels
        .iter()
        .map(|p| if p[0] > 0.0 { 1.0 } else { 0.0 })
        .collect();
    write_layers(
        out.as_ref(),
        &[("face", &face), ("edge", &edge), ("composite", &composite)],
        &[("edge.A", &alpha)],
    )
    .expect("write");
}
