//! Helpers for tests that run the real `edgeflux` binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn fixture(rel: &str) -> PathBuf {
    root().join("fixtures").join(rel)
}

/// Every fixture part and Blender export, at least `min` of them.
pub fn fixture_scenes(min: usize) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["parts", "blender", "comparison"] {
        let Ok(entries) = std::fs::read_dir(fixture(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(
        files.len() >= min,
        "expected at least {min} fixture scenes, found {}",
        files.len()
    );
    files
}

/// Run the binary; on failure of `expect_ok` show stdout and stderr.
pub fn run(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_edgeflux"));
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("run edgeflux")
}

pub fn show(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

pub fn run_ok(args: &[&dyn AsRef<std::ffi::OsStr>]) -> String {
    let out = run(args);
    assert!(out.status.success(), "edgeflux failed:\n{}", show(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `edgeflux inspect --json FILE`, parsed.
pub fn inspect(file: &Path) -> serde_json::Value {
    let text = run_ok(&[&"inspect", &"--json", &file]);
    serde_json::from_str(&text).expect("inspect --json prints JSON")
}

/// Whether tests that need an external tool (bpy, node) must run: the
/// README's test command sets EDGEFLUX_REQUIRE_EXTERNAL=1.
pub fn external_required() -> bool {
    std::env::var("EDGEFLUX_REQUIRE_EXTERNAL").is_ok_and(|v| v == "1")
}

/// Skip loudly, or fail when the tool is required.
pub fn skip_or_fail(what: &str) {
    if external_required() {
        panic!("{what} is required here (EDGEFLUX_REQUIRE_EXTERNAL=1) but not available");
    }
    eprintln!(
        "\n*** SKIPPED: {what} is not available. Run `bash tests/run.sh` to run this test. ***\n"
    );
}
