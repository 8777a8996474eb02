//! The Blender side: the Cycles reference harness's self-checks, the
//! reference renderer's interface, the Blender extension run headless, and
//! the compare report opened in headless Chromium. Without bpy these skip
//! loudly; `bash tests/run.sh` makes them required.

mod util;

use std::path::{Path, PathBuf};
use std::process::Command;

use edgeflux::compare::{read_channels, write_layers};
use serde_json::Value;
use util::*;

fn bpy_python() -> Option<PathBuf> {
    std::env::var_os("EDGEFLUX_BPY_PYTHON")
        .map(PathBuf::from)
        .filter(|p| p.exists())
}

fn result_line(out: &std::process::Output) -> Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("EDGEFLUX-JSON "))
        .unwrap_or_else(|| panic!("no result line:\n{}", show(out)));
    serde_json::from_str(line).expect("result JSON")
}

/// suite.py check: plane against the analytic radiance (0.1%), fillet
/// radius on the generated geometry (0.1%, also where fillets lie three
/// radii apart and the measure must tell them apart), every reference's recorded
/// noise (two seeds) below its bound, committed references current, and a
/// fresh render of one scene within the recorded noise of its reference.
#[test]
fn reference_harness_checks_itself() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("check.json");
    let out = Command::new(&python)
        .arg(root().join("plugins/blender/suite.py"))
        .arg("check")
        .arg("--json")
        .arg(&json)
        .output()
        .expect("run suite.py");
    let report = result_line(&out);
    eprintln!(
        "{}",
        String::from_utf8_lossy(&out.stderr)
            .lines()
            .filter(|l| l.starts_with("***"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(
        report["plane"]["ok"].as_bool().unwrap(),
        "plane check: {}",
        report["plane"]
    );
    assert!(
        report["close_fillets"]["ok"].as_bool().unwrap(),
        "fillets three radii apart: {}",
        report["close_fillets"]
    );
    let scenes = report["scenes"].as_object().unwrap();
    assert!(
        scenes.len() >= 5,
        "expected at least 5 comparison scenes, found {}",
        scenes.len()
    );
    for (name, s) in scenes {
        assert!(s["ok"].as_bool().unwrap(), "{name}: {s}");
    }
    assert!(
        report["fresh"]["ok"].as_bool().unwrap(),
        "fresh re-render: {}",
        report["fresh"]
    );
    assert!(out.status.success(), "{}", show(&out));
}

/// The harness gives every fillet strip corner the UV of its projection
/// onto the face of its side, the edge pass's model
/// (`fillets.project_strip_attributes`; the Bevel modifier alone leaves the
/// profile's middle vertex at the sharp corner's UV, 48 of coloured_metal's
/// 1,536 strip corners), within fillet_uvs.py's 1e-5 in UV. On the two
/// textured comparison cubes, and on generated textured parts with
/// concave, 60° and 90° edges and faces of many triangles: an L-bracket, a
/// hex prism and a plate with a boss and a pocket (the harness before this
/// check left 72 strip corners off on the bracket and 648 on the hex, where
/// it moves the modifier's elliptic profiles onto exact arcs). Corner
/// patches keep the modifier's UVs and are only counted.
#[test]
fn reference_fillet_strips_take_their_projections_uvs() {
    use edgeflux::parts::scene::{
        box_projection_uvs, png_rgb, write_scene, SceneSpec, TextureSpec,
    };
    let Some(python) = bpy_python() else {
        return skip_or_fail("bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let mut scenes: Vec<(String, PathBuf)> = ["coloured_metal", "textured_plastic"]
        .iter()
        .map(|s| (s.to_string(), fixture(&format!("comparison/{s}.glb"))))
        .collect();
    let parts = [
        ("bracket", edgeflux::parts::l_bracket(1.2, 1.0, 0.25, 0.8)),
        ("hex", edgeflux::parts::hex_prism(1.0, 0.6)),
        (
            "boss_and_pocket",
            edgeflux::parts::boss_and_pocket_scene().mesh,
        ),
    ];
    for (name, mesh) in parts {
        let mut spec = SceneSpec::new(name, mesh);
        spec.textures = Some(TextureSpec {
            uvs: box_projection_uvs(&spec.mesh, 1.5),
            base_color: Some(png_rgb(8, 8, |x, y| {
                [40 + 25 * x as u8, 200 - 20 * y as u8, 90]
            })),
            metallic_roughness: None,
        });
        let plain = dir.path().join(format!("{name}.glb"));
        write_scene(&spec, &plain).unwrap();
        let annotated = dir.path().join(format!("{name}.annotated.glb"));
        let options = edgeflux::AnnotateOptions {
            radius: edgeflux::RadiusSpec::Absolute(0.03),
            ..Default::default()
        };
        edgeflux::annotate_file(
            &plain,
            &annotated,
            &edgeflux::ReadOptions::default(),
            &options,
            &Default::default(),
        )
        .unwrap();
        scenes.push((name.to_string(), annotated));
    }
    for (scene, path) in scenes {
        let out = Command::new(&python)
            .arg(root().join("plugins/blender/fillet_uvs.py"))
            .arg(&path)
            .output()
            .expect("run fillet_uvs.py");
        assert!(out.status.success(), "{scene}: {}", show(&out));
        let report = result_line(&out);
        let objects = report.as_object().unwrap();
        assert!(!objects.is_empty(), "{scene}: no textured object");
        for (object, counts) in objects {
            let strips = &counts["strips"];
            let matched = strips["matched"].as_u64().unwrap();
            let missed = strips["middle"].as_u64().unwrap() + strips["other"].as_u64().unwrap();
            eprintln!(
                "{scene} {object}: strips {strips}, patches {}",
                counts["patches"]
            );
            assert!(
                matched > 0 && missed == 0,
                "{scene} {object}: strip corners off their projection's UV: {strips}"
            );
        }
    }
}

/// reference.py refuses a scene without an annotation, naming it.
#[test]
fn reference_renderer_needs_an_annotation() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(&python)
        .arg(root().join("plugins/blender/reference.py"))
        .arg(fixture("parts/box.gltf"))
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("box.gltf") && stderr.contains("edgeflux annotate"),
        "{stderr}"
    );
}

/// The extension installs with Blender's extension machinery (into a
/// temporary user directory), fillets an imported annotated glTF and loads
/// an edgeflux EXR into the compositor.
#[test]
fn blender_extension_works_headless() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("layers.exr");
    let img = edgeflux::compare::Rgb::new(32, 24);
    write_layers(
        &exr,
        &[("face", &img), ("edge", &img), ("composite", &img)],
        &[],
    )
    .unwrap();
    let out = Command::new(&python)
        .arg(root().join("plugins/blender/test_extension.py"))
        .arg(fixture("comparison/l_bracket_sun.glb"))
        .arg(&exr)
        .env("BLENDER_USER_RESOURCES", dir.path().join("blender-user"))
        .output()
        .unwrap();
    let r = result_line(&out);
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(r["installed_as"], "extension", "{r}");
    assert_eq!(r["weighted_edges"], r["annotated_edges"]);
}

/// Our layers for a test: the reference's own images, the edge layer 2%
/// brighter, written as an edgeflux multi-layer EXR.
fn fake_ours(reference: &Path, out: &Path) {
    let read = |f: &str| {
        read_channels(&reference.join(f))
            .unwrap()
            .rgb(&reference.join(f), "")
            .unwrap()
    };
    let (face, mut edge, full) = (read("face.exr"), read("edge.exr"), read("full.exr"));
    for p in &mut edge.pixels {
        *p = p.map(|v| v * 1.02);
    }
    write_layers(
        out,
        &[("face", &face), ("edge", &edge), ("composite", &full)],
        &[],
    )
    .unwrap();
}

/// The HTML report opens in headless Chromium; the screenshot shows the
/// three images per layer and the scatter plot.
#[test]
fn compare_report_opens_in_chromium() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let Some(chromium) = std::env::var_os("EDGEFLUX_CHROMIUM")
        .map(PathBuf::from)
        .filter(|p| p.exists())
    else {
        return skip_or_fail("chromium (EDGEFLUX_CHROMIUM)");
    };
    let out = Command::new(&python)
        .arg(root().join("plugins/blender/suite.py"))
        .args(["path", "cube_four_lights"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let reference = PathBuf::from(
        String::from_utf8_lossy(&out.stdout)
            .trim()
            .lines()
            .last()
            .unwrap()
            .to_string(),
    );
    let dir = tempfile::tempdir().unwrap();
    let ours = dir.path().join("ours.exr");
    fake_ours(&reference, &ours);
    let report = dir.path().join("report");
    let json = dir.path().join("edge.json");
    let text = run_ok(&[
        &"compare",
        &ours,
        &reference,
        &"--layer",
        &"edge",
        &"--report",
        &report,
        &"--json",
        &json,
    ]);
    assert!(text.contains("per-edge band flux"), "{text}");
    let m: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    // 2% brighter everywhere: flux ratio 1.02 and every band 1.02.
    assert!(
        (m["flux_ratio_unmasked_pixels"].as_f64().unwrap() - 1.02).abs() < 1e-4,
        "{m}"
    );
    let bands = m["bands"]
        .as_array()
        .expect("reference edge ids give bands");
    assert!(bands.len() >= 6, "{} bands", bands.len());
    for b in bands {
        let (o, r) = (
            b["ours"].as_f64().unwrap(),
            b["reference"].as_f64().unwrap(),
        );
        if r > 0.0 {
            assert!((o / r - 1.02).abs() < 1e-4, "{b}");
        }
    }
    assert!(report.join("scatter.svg").exists());
    let shot = dir.path().join("report.png");
    let profile = dir.path().join("chromium-profile");
    let out = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1400,2400",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", report.join("index.html").display()))
        .output()
        .unwrap();
    assert!(shot.exists(), "no screenshot:\n{}", show(&out));
    let keep = root().join("target").join("report-screenshot.png");
    let _ = std::fs::copy(&shot, &keep);
    let img = image::open(&shot).unwrap().to_rgb8();
    // The page is light grey; the images are black with bright edges and
    // the plot has blue points: count pixels of each kind.
    let dark = img.pixels().filter(|p| p.0.iter().all(|&c| c < 20)).count();
    let blue = img
        .pixels()
        .filter(|p| p.0[2] > 150 && p.0[0] < 80 && p.0[1] < 80)
        .count();
    assert!(dark > 100_000, "the images do not show: {dark} dark pixels");
    assert!(
        blue > 50,
        "the scatter plot does not show: {blue} blue pixels"
    );
    let keep = root().join("target").join("report-screenshot.png");
    let _ = std::fs::copy(&shot, &keep);
}
