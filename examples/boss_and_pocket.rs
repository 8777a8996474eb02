//! Write the plate with a boss and a pocket (`parts::plate_with_boss_and_pocket`:
//! every kind of corner where three fillets meet) as a glTF scene with a
//! camera and the default lights, for checking corner patches and shadows
//! against Cycles:
//!
//!     cargo run --release --example boss_and_pocket -- boss.glb
//!     edgeflux annotate boss.glb -o boss.annotated.glb --radius 0.01
//!     PYTHON plugins/blender/reference.py boss.annotated.glb --out bossref \
//!         --width 480 --height 360 --spp 512 --layers full,edge
//!     edgeflux render boss.annotated.glb -o boss.exr --width 480 --height 360
//!     edgeflux compare boss.exr bossref --layer edge

use edgeflux::parts::{plate_with_boss_and_pocket, write_scene, SceneSpec};
use glam::{Vec2, Vec3};

fn main() {
    let Some(out) = std::env::args().nth(1) else {
        eprintln!("usage: boss_and_pocket OUT.glb");
        std::process::exit(2);
    };
    let part = plate_with_boss_and_pocket(
        Vec2::new(1.0, 0.6),
        0.12,
        0.2,
        0.08,
        Vec2::new(0.3, 0.3),
        Vec2::new(0.7, 0.3),
    );
    let mut spec = SceneSpec::new("boss_and_pocket", part);
    spec.view_direction = Vec3::new(0.3, -0.6, 1.0);
    spec.base_color = [0.9, 0.64, 0.35, 1.0];
    if let Err(e) = write_scene(&spec, std::path::Path::new(&out)) {
        eprintln!("error: {out}: {e}");
        std::process::exit(1);
    }
    println!("wrote {out}");
}
