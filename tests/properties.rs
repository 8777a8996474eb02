//! Property tests: feature edges do not depend on where the part is, how it
//! is turned or scaled, or in which order its triangles and corners come.

mod util;

use edgeflux::annotate::AnnotateOptions;
use edgeflux::{annotate, load, ReadOptions};
use glam::{Quat, Vec3};
use proptest::prelude::*;

fn counts(loaded: &edgeflux::load::Loaded) -> (usize, usize, usize, usize) {
    let a = annotate(loaded, &AnnotateOptions::default()).expect("annotates");
    let c = a.counts();
    (c.convex, c.concave, c.boundary, c.non_manifold)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn counts_survive_rigid_motion_scale_and_reordering(
        axis in (-1.0f32..1.0, -1.0f32..1.0, 0.1f32..1.0),
        angle in 0.0f32..std::f32::consts::TAU,
        shift in (-100.0f32..100.0, -100.0f32..100.0, -100.0f32..100.0),
        scale in 0.01f32..100.0,
        seed in any::<u64>(),
        part in 0usize..4,
    ) {
        let name = ["parts/l_bracket.glb", "parts/hex_nut.glb", "parts/stepped_shaft.glb", "parts/spur_gear.glb"][part];
        let mut loaded = load(&util::fixture(name), &ReadOptions::default()).unwrap();
        let expected = counts(&loaded);
        let q = Quat::from_axis_angle(Vec3::new(axis.0, axis.1, axis.2).normalize(), angle);
        let t = Vec3::new(shift.0, shift.1, shift.2);
        let mesh = &mut loaded.meshes[0];
        for p in &mut mesh.positions {
            *p = q * (*p * scale) + t;
        }
        // Shuffle triangles and rotate each one's corners (same winding).
        let mut state = seed | 1;
        let mut next = move || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; state };
        let n = mesh.triangles.len();
        for i in (1..n).rev() {
            let j = (next() % (i as u64 + 1)) as usize;
            mesh.triangles.swap(i, j);
        }
        for tri in &mut mesh.triangles {
            tri.rotate_left((next() % 3) as usize);
        }
        mesh.primitives[0].material = None;
        prop_assert_eq!(counts(&loaded), expected);
    }
}
