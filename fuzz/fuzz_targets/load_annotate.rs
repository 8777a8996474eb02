//! Any bytes, as a .glb or a .gltf, must give Ok or a clean Err from the
//! loader, the annotator and the writer: never a panic, a hang or a huge
//! allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("edgeflux-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let name = if data.starts_with(b"glTF") { "in.glb" } else { "in.gltf" };
    let file = dir.join(name);
    if std::fs::write(&file, data).is_err() {
        return;
    }
    let Ok(loaded) = edgeflux::load(&file, &edgeflux::ReadOptions::default()) else { return };
    let Ok(annotation) = edgeflux::annotate(&loaded, &Default::default()) else { return };
    let _ = edgeflux::write::build(&loaded.document, &annotation, &dir.join("out.glb"));
    let _ = edgeflux::inspect::inspect(&loaded);
});
