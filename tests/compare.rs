//! `edgeflux compare` on synthetic images with known answers, its input
//! checks, its outputs (JSON, difference PNG, HTML report), and agreement of
//! its metrics with the harness's Python metrics.

mod util;

use std::path::{Path, PathBuf};
use std::process::Command;

use edgeflux::compare::{write_layers, Rgb};
use serde_json::Value;
use util::*;

/// A smooth test image with a bright thin line, like an edge layer.
fn pattern(w: usize, h: usize, gain: f32) -> Rgb {
    let mut img = Rgb::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let base = 0.1 + 0.4 * (x as f32 / w as f32) * (y as f32 / h as f32);
            let line = if x == w / 2 { 3.0 } else { 0.0 };
            let v = (base + line) * gain;
            img.pixels[y * w + x] = [v, 0.8 * v, 0.6 * v];
        }
    }
    img
}

/// OURS with layers face, edge, composite; REFERENCE with a default layer.
fn files(dir: &Path, gain: f32, size: (usize, usize)) -> (PathBuf, PathBuf) {
    let reference = pattern(40, 30, 1.0);
    let ours = pattern(size.0, size.1, gain);
    let ours_file = dir.join("ours.exr");
    write_layers(
        &ours_file,
        &[("face", &ours), ("edge", &ours), ("composite", &ours)],
        &[],
    )
    .unwrap();
    let ref_file = dir.join("reference.exr");
    write_layers(&ref_file, &[("", &reference)], &[]).unwrap();
    (ours_file, ref_file)
}

#[test]
fn scaled_layer_gives_its_scale_as_flux_ratio_and_error() {
    let dir = tempfile::tempdir().unwrap();
    let (ours, reference) = files(dir.path(), 1.02, (40, 30));
    let json = dir.path().join("m.json");
    run_ok(&[
        &"compare", &ours, &reference, &"--layer", &"face", &"--json", &json,
    ]);
    let m: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    // ours = 1.02 × reference: flux ratio 1.02, relative MAE 0.02.
    assert!(
        (m["flux_ratio_unmasked_pixels"].as_f64().unwrap() - 1.02).abs() < 1e-5,
        "{m}"
    );
    assert!(
        (m["metrics"]["rel_mae"].as_f64().unwrap() - 0.02).abs() < 1e-5,
        "{m}"
    );
    // A 2% flux error is outside the face layer's 1% tolerance.
    let checks = m["checks"].as_array().unwrap();
    let flux = checks
        .iter()
        .find(|c| c["name"].as_str().unwrap().contains("flux"))
        .unwrap();
    assert_eq!(flux["ok"], false);
    assert_eq!(m["ok"], false);
    let out = run(&[
        &"compare", &ours, &reference, &"--layer", &"face", &"--check",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    let out = run(&[
        &"compare",
        &ours,
        &reference,
        &"--layer",
        &"face",
        &"--check",
        &"--flux-tol",
        &"0.025",
        &"--rmse-tol",
        &"0.1",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}

#[test]
fn identical_images_pass_every_layer() {
    let dir = tempfile::tempdir().unwrap();
    let (ours, reference) = files(dir.path(), 1.0, (40, 30));
    for layer in ["face", "edge", "composite"] {
        let out = run(&[
            &"compare", &ours, &reference, &"--layer", &layer, &"--check",
        ]);
        assert!(out.status.success(), "{layer}: {}", show(&out));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("[pass]"), "{}", show(&out));
        // Band flux is an edge-layer measure: the other layers say so
        // rather than that edge ids are missing (these files have none).
        let band_line = if layer == "edge" {
            "n/a (no edge ids"
        } else {
            "measured on the edge layer only"
        };
        assert!(stdout.contains(band_line), "{layer}: {}", show(&out));
    }
}

#[test]
fn resolution_and_channels_are_checked_first() {
    let dir = tempfile::tempdir().unwrap();
    let (ours, reference) = files(dir.path(), 1.0, (20, 30));
    let out = run(&[&"compare", &ours, &reference, &"--layer", &"edge"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("20×30") && stderr.contains("40×30"),
        "{stderr}"
    );
    // A file without the asked layer names what it has.
    let only_face = dir.path().join("face_only.exr");
    write_layers(&only_face, &[("face", &pattern(40, 30, 1.0))], &[]).unwrap();
    let out = run(&[&"compare", &only_face, &reference, &"--layer", &"edge"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("edge.R") && stderr.contains("face"),
        "{stderr}"
    );
    let out = run(&[
        &"compare",
        &dir.path().join("missing.exr"),
        &reference,
        &"--layer",
        &"edge",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.exr"));
}

#[test]
fn difference_png_and_report_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let (ours, reference) = files(dir.path(), 1.1, (40, 30));
    let diff = dir.path().join("diff.png");
    let report = dir.path().join("report");
    run_ok(&[
        &"compare",
        &ours,
        &reference,
        &"--layer",
        &"edge",
        &"--diff",
        &diff,
        &"--report",
        &report,
    ]);
    let png = image::open(&diff).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (40, 30));
    // Ours is brighter everywhere: the difference is red, never blue.
    assert!(png.pixels().all(|p| p.0[0] >= p.0[2]));
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    for needle in [
        "edge_ours.png",
        "edge_cycles.png",
        "edge_difference.png",
        "relative RMSE",
        "FAIL",
    ] {
        assert!(html.contains(needle), "report lacks {needle}");
    }
    assert!(report.join("edge_ours.png").exists());
}

#[test]
fn band_flux_uses_the_edge_id_channel() {
    let dir = tempfile::tempdir().unwrap();
    let reference = pattern(40, 30, 1.0);
    let mut ours = reference.clone();
    // Edge 1 is the bright line at x = 20; make ours 4% brighter there.
    let mut ids = vec![0f32; 40 * 30];
    for y in 0..30 {
        ids[y * 40 + 20] = 1.0;
        ours.pixels[y * 40 + 20] = reference.pixels[y * 40 + 20].map(|v| v * 1.04);
    }
    let ours_file = dir.path().join("ours.exr");
    write_layers(&ours_file, &[("edge", &ours)], &[("edgeid", &ids)]).unwrap();
    let ref_file = dir.path().join("reference.exr");
    write_layers(&ref_file, &[("", &reference)], &[]).unwrap();
    let json = dir.path().join("m.json");
    run_ok(&[
        &"compare", &ours_file, &ref_file, &"--layer", &"edge", &"--json", &json,
    ]);
    let m: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let bands = m["bands"].as_array().unwrap();
    assert_eq!(bands.len(), 1);
    let ratio = bands[0]["ours"].as_f64().unwrap() / bands[0]["reference"].as_f64().unwrap();
    // The band is the line grown by a pixel each side, where both agree.
    assert!(ratio > 1.0 && ratio < 1.04, "{ratio}");
    let band_check = m["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"].as_str().unwrap().contains("band"))
        .cloned();
    assert_eq!(band_check.unwrap()["ok"], true);
}

/// The Rust metrics equal the harness's numpy metrics on the same images.
#[test]
fn metrics_agree_with_the_python_harness() {
    let Some(python) = std::env::var_os("EDGEFLUX_BPY_PYTHON")
        .map(PathBuf::from)
        .filter(|p| p.exists())
    else {
        return skip_or_fail("Python with OpenEXR (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let reference = pattern(40, 30, 1.0);
    let mut ours = pattern(40, 30, 1.0);
    for (i, p) in ours.pixels.iter_mut().enumerate() {
        let wobble = 1.0 + 0.05 * ((i * 7919 % 97) as f32 / 97.0 - 0.5);
        *p = p.map(|v| v * wobble);
    }
    let a = dir.path().join("a.exr");
    let b = dir.path().join("b.exr");
    write_layers(&a, &[("", &ours)], &[]).unwrap();
    write_layers(&b, &[("", &reference)], &[]).unwrap();
    let rust = edgeflux::compare::compare_images(&ours, &reference, None);
    let script = r#"
import sys, json
sys.path.insert(0, sys.argv[1])
from edgeflux_blender import metrics
a = metrics.read_exr_rgb(sys.argv[2]); b = metrics.read_exr_rgb(sys.argv[3])
print(json.dumps(metrics.compare(a, b)))
"#;
    let out = Command::new(python)
        .arg("-c")
        .arg(script)
        .arg(root().join("plugins/blender"))
        .arg(&a)
        .arg(&b)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let py: Value = serde_json::from_slice(&out.stdout).unwrap();
    for (name, value) in [
        ("flux_ratio", rust.flux_ratio),
        ("rel_rmse", rust.rel_rmse),
        ("rel_rmse_blur3", rust.rel_rmse_blur3),
        ("rel_mae", rust.rel_mae),
    ] {
        let p = py[name].as_f64().unwrap();
        // Both sum in f64 from f32 pixels; they differ only in summation order.
        assert!(
            (p - value).abs() <= 1e-6 * value.abs().max(1e-3),
            "{name}: Rust {value} vs Python {p}"
        );
    }
}
