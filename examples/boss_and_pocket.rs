//! Write the plate with a boss and a pocket (`parts::boss_and_pocket_scene`:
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

fn main() {
    let Some(out) = std::env::args().nth(1) else {
        eprintln!("usage: boss_and_pocket OUT.glb");
        std::process::exit(2);
    };
    let spec = edgeflux::parts::boss_and_pocket_scene();
    if let Err(e) = edgeflux::parts::write_scene(&spec, std::path::Path::new(&out)) {
        eprintln!("error: {out}: {e}");
        std::process::exit(1);
    }
    println!("wrote {out}");
}
