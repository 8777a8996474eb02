//! Write `src/shade/tables.rs`: the GGX albedo and Fresnel-factor tables,
//! computed by quadrature (`edgeflux::shade::tables_source`).
//!
//! `cargo run --release --example shade_tables [-- PATH]`

use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let path = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src/shade/tables.rs"));
    let text = edgeflux::shade::tables_source();
    // Atomically: a temporary file beside the target, then a rename.
    let tmp = path.with_extension("rs.tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, &path)?;
    println!("wrote {}", path.display());
    Ok(())
}
