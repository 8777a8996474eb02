//! `edgeflux annotate` and `inspect` on the fixture parts: known answers,
//! preservation of the input, idempotence, options and errors.

mod util;

use std::path::Path;

use edgeflux::annotate::{flags, AnnotateOptions, RadiusSpec};
use edgeflux::{annotate, load, ReadOptions};
use serde_json::Value;
use util::*;

fn annotate_default(file: &Path) -> edgeflux::Annotation {
    let loaded = load(file, &ReadOptions::default()).expect("fixture loads");
    annotate(&loaded, &AnnotateOptions::default()).expect("fixture annotates")
}

fn totals(file: &Path) -> (u64, u64, u64, u64) {
    let r = inspect(file);
    let e = &r["edges"];
    let get = |k: &str| {
        e[k].as_u64()
            .unwrap_or_else(|| panic!("edges.{k} is an integer in {r}"))
    };
    (
        get("convex"),
        get("concave"),
        get("boundary"),
        get("non_manifold"),
    )
}

#[test]
fn known_answers_for_the_parts() {
    assert_eq!(
        totals(&fixture("parts/box.gltf")),
        (12, 0, 0, 0),
        "box: 12 convex edges"
    );
    assert_eq!(
        totals(&fixture("parts/l_bracket.glb")),
        (17, 1, 0, 0),
        "L-bracket: 17 convex, 1 concave"
    );
    // Hex nut: 6 outer corners + 12 outer rims + 2 × 48 hole rims.
    assert_eq!(totals(&fixture("parts/hex_nut.glb")), (114, 0, 0, 0));
}

#[test]
fn box_edges_are_right_angles_in_the_documented_frame() {
    let a = annotate_default(&fixture("parts/box.gltf"));
    let edges = &a.meshes[0].edges;
    assert_eq!(edges.len(), 12);
    for e in edges {
        assert_eq!(e.flags & flags::CONCAVE, 0);
        assert!(
            (e.phi[1] - std::f32::consts::FRAC_PI_2).abs() < 1e-5,
            "phi1 = {}",
            e.phi[1]
        );
        let t = (e.p1 - e.p0).normalize();
        let w = t.cross(e.normal_a);
        // N(phi1) = cos(phi1) U + sin(phi1) W must equal normal_b.
        let n1 = e.phi[1].cos() * e.normal_a + e.phi[1].sin() * w;
        assert!(
            (n1 - e.normal_b).length() < 1e-5,
            "frame: {n1} vs {}",
            e.normal_b
        );
    }
}

#[test]
fn nut_hole_wall_is_smooth_and_its_rims_are_convex_right_angles() {
    let a = annotate_default(&fixture("parts/hex_nut.glb"));
    let hole_radius = 0.3f32;
    let mut rims = 0;
    for e in &a.meshes[0].edges {
        let on_hole = |p: glam::Vec3| (p.truncate().length() - hole_radius).abs() < 1e-4;
        if on_hole(e.p0) && on_hole(e.p1) {
            assert!(
                (e.p0.z - e.p1.z).abs() < 1e-6,
                "an edge along the hole wall is a feature: {e:?}"
            );
            assert_eq!(e.flags & flags::CONCAVE, 0);
            assert!((e.phi[1] - std::f32::consts::FRAC_PI_2).abs() < 1e-4);
            rims += 1;
        }
    }
    assert_eq!(rims, 96, "two rims of 48 segments");
}

#[test]
fn shaft_sides_have_no_features() {
    let a = annotate_default(&fixture("parts/stepped_shaft.glb"));
    let m = &a.meshes[0];
    assert!(!m.edges.is_empty());
    for e in &m.edges {
        assert!(
            (e.p0.z - e.p1.z).abs() < 1e-6,
            "feature edge along a cylinder side: {e:?}"
        );
    }
    // Three steps: four convex rims and two concave shoulders of 64 segments.
    assert_eq!((m.counts.convex, m.counts.concave), (256, 128));
}

#[test]
fn radius_is_clamped_where_the_fillet_cannot_fit() {
    let loaded = load(&fixture("parts/box.gltf"), &ReadOptions::default()).unwrap();
    let options = AnnotateOptions {
        radius: RadiusSpec::Absolute(1.0),
        ..Default::default()
    };
    let a = annotate(&loaded, &options).unwrap();
    let m = &a.meshes[0];
    assert_eq!(m.clamped, 12);
    // The box is 1 × 0.8 × 0.6: each 90° fillet may take half of the
    // narrower adjacent face, so radii are 0.3 (touching the 0.6 faces) or
    // 0.4 (between the 1.0 and 0.8 faces).
    for e in &m.edges {
        assert!(e.flags & flags::CLAMPED != 0);
        let r = e.radius;
        assert!(
            (r - 0.3).abs() < 1e-4 || (r - 0.4).abs() < 1e-4,
            "radius {r}"
        );
    }
    let small = AnnotateOptions {
        radius: RadiusSpec::Absolute(0.01),
        ..Default::default()
    };
    assert_eq!(annotate(&loaded, &small).unwrap().clamped(), 0);
}

#[test]
fn radius_from_extras_overrides_the_option() {
    // The plate's node carries extras.edgeflux_radius = 0.01.
    let a = annotate_default(&fixture("parts/plate_with_holes.glb"));
    for e in &a.meshes[0].edges {
        assert!(e.flags & flags::FROM_EXTRAS != 0);
        assert!(e.radius <= 0.01 + 1e-7, "radius {}", e.radius);
    }
    // A material radius beats the node's.
    let dir = tempfile::tempdir().unwrap();
    let src = fixture("parts/box.gltf");
    let mut json: Value = serde_json::from_slice(&std::fs::read(&src).unwrap()).unwrap();
    json["materials"][0]["extras"] = serde_json::json!({ "edgeflux_radius": 0.02 });
    json["nodes"][0]["extras"] = serde_json::json!({ "edgeflux_radius": 0.05 });
    std::fs::copy(fixture("parts/box.bin"), dir.path().join("box.bin")).unwrap();
    let file = dir.path().join("box.gltf");
    std::fs::write(&file, serde_json::to_vec(&json).unwrap()).unwrap();
    let a = annotate_default(&file);
    assert!(a.meshes[0]
        .edges
        .iter()
        .all(|e| (e.radius - 0.02).abs() < 1e-7));
    json["materials"][0]["extras"] = serde_json::json!({ "edgeflux_radius": "big" });
    std::fs::write(&file, serde_json::to_vec(&json).unwrap()).unwrap();
    let out = run(&[&"annotate", &file, &"-o", &dir.path().join("o.glb")]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("materials[0].extras.edgeflux_radius"),
        "{}",
        show(&out)
    );
}

#[test]
fn angle_option_changes_what_is_sharp() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nut.glb");
    run_ok(&[
        &"annotate",
        &fixture("parts/hex_nut.glb"),
        &"-o",
        &out,
        &"--angle",
        &"70",
    ]);
    // The six 60° outer corners are no longer sharp at 70°.
    assert_eq!(totals(&out), (108, 0, 0, 0));
}

/// Annotate every fixture to both formats; annotating the result again
/// gives the same bytes, and converting .glb → .gltf → .glb is lossless.
#[test]
fn annotating_twice_gives_the_same_bytes() {
    for file in fixture_scenes(6) {
        let dir = tempfile::tempdir().unwrap();
        for ext in ["glb", "gltf"] {
            let once = dir.path().join(format!("once.{ext}"));
            run_ok(&[&"annotate", &file, &"-o", &once]);
            let first = std::fs::read(&once).unwrap();
            run_ok(&[&"annotate", &once, &"--in-place"]);
            assert_eq!(
                first,
                std::fs::read(&once).unwrap(),
                "{} ({ext}) changed on re-annotation",
                file.display()
            );
        }
        let glb = dir.path().join("a.glb");
        let gltf = dir.path().join("b.gltf");
        let back = dir.path().join("c.glb");
        run_ok(&[&"annotate", &file, &"-o", &glb]);
        run_ok(&[&"annotate", &glb, &"-o", &gltf]);
        run_ok(&[&"annotate", &gltf, &"-o", &back]);
        assert_eq!(
            std::fs::read(&glb).unwrap(),
            std::fs::read(&back).unwrap(),
            "{}",
            file.display()
        );
    }
}

/// Everything we did not touch survives: the JSON outside our additions,
/// and the original buffer bytes. An annotated fixture is annotated again
/// at the angle it was annotated with (the angle sweep's is 20°), so that
/// its own accessors come back the same.
#[test]
fn everything_else_in_the_file_survives() {
    for file in fixture_scenes(6) {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.glb");
        let before = load(&file, &ReadOptions::default()).unwrap().document;
        let stored_angle = before.json["meshes"]
            .as_array()
            .into_iter()
            .flatten()
            .find_map(|m| m["extras"]["edgeflux_v1"]["settings"]["angle_deg"].as_f64())
            .unwrap_or(30.0)
            .to_string();
        run_ok(&[&"annotate", &file, &"-o", &out, &"--angle", &stored_angle]);
        let after = load(&out, &ReadOptions::default()).unwrap().document;
        for key in [
            "asset",
            "scene",
            "scenes",
            "nodes",
            "cameras",
            "materials",
            "extensions",
            "extensionsUsed",
            "textures",
            "images",
            "samplers",
        ] {
            assert_eq!(
                before.json.get(key),
                after.json.get(key),
                "{}: '{key}' changed",
                file.display()
            );
        }
        let list = |d: &edgeflux::load::Document, k: &str| {
            d.json[k].as_array().cloned().unwrap_or_default()
        };
        for key in ["accessors", "bufferViews"] {
            let (b, a) = (list(&before, key), list(&after, key));
            assert_eq!(
                &a[..b.len()],
                &b[..],
                "{}: original {key} changed",
                file.display()
            );
        }
        let (b, a) = (list(&before, "meshes"), list(&after, "meshes"));
        for (mb, ma) in b.iter().zip(&a) {
            // Compare both without our key (an annotated input has it too).
            let strip = |m: &Value, had_extras: bool| {
                let mut m = m.clone();
                if let Some(extras) = m.get_mut("extras").and_then(Value::as_object_mut) {
                    extras.shift_remove("edgeflux_v1");
                    if extras.is_empty() && !had_extras {
                        m.as_object_mut().unwrap().shift_remove("extras");
                    }
                }
                m
            };
            assert!(ma.pointer("/extras/edgeflux_v1").is_some());
            let had = mb.get("extras").is_some_and(|e| {
                e.as_object()
                    .is_some_and(|o| o.keys().any(|k| k != "edgeflux_v1"))
            });
            assert_eq!(
                strip(mb, had),
                strip(ma, had),
                "{}: mesh changed beyond our key",
                file.display()
            );
        }
        let original = &before.buffers[0][..before.root.buffers[0].byte_length.0 as usize];
        assert_eq!(
            &after.buffers[0][..original.len()],
            original,
            "{}: buffer bytes changed",
            file.display()
        );
    }
}

#[test]
fn inspect_reads_the_stored_annotation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bracket.glb");
    run_ok(&[
        &"annotate",
        &fixture("parts/l_bracket.glb"),
        &"-o",
        &out,
        &"--radius",
        &"0.02",
    ]);
    let r = inspect(&out);
    assert_eq!(r["annotated"], true);
    assert_eq!(r["edges"]["convex"], 17);
    assert_eq!(r["edges"]["concave"], 1);
    assert!(
        (r["radius"]["max"].as_f64().unwrap() - 0.02).abs() < 1e-7,
        "{r}"
    );
    let text = run_ok(&[&"inspect", &out]);
    assert!(text.contains("17 convex, 1 concave"), "{text}");
    let plain = inspect(&fixture("parts/l_bracket.glb"));
    assert_eq!(plain["annotated"], false);
}

#[test]
fn the_input_is_never_overwritten_unless_asked() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("box.glb");
    run_ok(&[&"annotate", &fixture("parts/box.gltf"), &"-o", &file]);
    let bytes = std::fs::read(&file).unwrap();
    let out = run(&[&"annotate", &file, &"-o", &file, &"--radius", &"0.1"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--in-place"));
    assert_eq!(std::fs::read(&file).unwrap(), bytes);
    run_ok(&[&"annotate", &file, &"--in-place", &"--radius", &"0.1"]);
    assert_ne!(std::fs::read(&file).unwrap(), bytes);
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn output_in_another_directory_carries_its_buffers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sub").join("box.gltf");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    run_ok(&[&"annotate", &fixture("parts/box.gltf"), &"-o", &out]);
    assert!(dir.path().join("sub/box.bin").exists());
    assert_eq!(totals(&out), (12, 0, 0, 0));
}

#[test]
fn bad_options_are_refused_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.glb");
    for args in [
        vec!["--angle", "200"],
        vec!["--radius", "-1"],
        vec!["--radius-rel", "3"],
        vec!["--weld", "nan"],
        vec!["--radius", "1", "--radius-rel", "0.1"],
    ] {
        let mut all: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&"annotate", &"x", &"-o", &out];
        let fixture = fixture("parts/box.gltf");
        all[1] = &fixture;
        for a in &args {
            all.push(a);
        }
        let o = run(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", show(&o));
        assert!(!out.exists());
    }
    let o = run(&[
        &"annotate",
        &fixture("parts/box.gltf"),
        &"-o",
        &dir.path().join("o.obj"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".gltf or .glb"));
}

/// Every file in fixtures/bad/ is refused with exit code 2 and a message
/// that names the file and the place, nothing is written, and nothing panics.
#[test]
fn bad_input_corpus_gives_clear_errors() {
    let expected: serde_json::Map<String, Value> =
        serde_json::from_slice(&std::fs::read(fixture("bad/expected.json")).unwrap()).unwrap();
    assert!(expected.len() >= 12, "corpus too small: {}", expected.len());
    let mut seen = 0;
    for entry in std::fs::read_dir(fixture("bad")).unwrap().flatten() {
        let path = entry.path();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        if name == "expected.json" {
            continue;
        }
        let fragment = expected
            .get(&name)
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("{name} missing from expected.json"));
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.glb");
        for cmd in [vec!["annotate"], vec!["inspect"]] {
            let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = cmd
                .iter()
                .map(|c| c as &dyn AsRef<std::ffi::OsStr>)
                .collect();
            args.push(&path);
            if cmd[0] == "annotate" {
                args.push(&"-o");
                args.push(&out);
            }
            let o = run(&args);
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name}: {}", show(&o));
            assert!(!stderr.contains("panicked"), "{name}: {}", show(&o));
            assert!(
                stderr.starts_with("error: ") && stderr.contains(&name),
                "{name}: error must name the file: {stderr}"
            );
            assert!(
                stderr.contains(fragment),
                "{name}: error must mention '{fragment}': {stderr}"
            );
            assert_eq!(
                stderr.lines().count(),
                1,
                "{name}: one line per error: {stderr}"
            );
        }
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{name}: something was written"
        );
        seen += 1;
    }
    assert_eq!(seen, expected.len());
}

#[test]
fn points_and_lines_are_skipped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixture("parts/box.gltf");
    let mut json: Value = serde_json::from_slice(&std::fs::read(&src).unwrap()).unwrap();
    let mut lines = json["meshes"][0]["primitives"][0].clone();
    lines["mode"] = serde_json::json!(1);
    json["meshes"][0]["primitives"]
        .as_array_mut()
        .unwrap()
        .push(lines);
    std::fs::copy(fixture("parts/box.bin"), dir.path().join("box.bin")).unwrap();
    let file = dir.path().join("box.gltf");
    std::fs::write(&file, serde_json::to_vec(&json).unwrap()).unwrap();
    let o = run(&[&"annotate", &file, &"-o", &dir.path().join("o.glb")]);
    assert!(o.status.success(), "{}", show(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("meshes[0].primitives[1]") && stderr.contains("LINES"),
        "{stderr}"
    );
}

/// The committed fixtures are what the generators make now, so a change to
/// the parts, the scene writer or annotate cannot leave them (and the Cycles
/// references keyed on them) silently stale.
#[test]
fn committed_fixtures_match_their_generators() {
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    let parts = edgeflux::parts::write_fixtures(&dir.path().join("parts")).unwrap();
    let comparison =
        edgeflux::parts::write_comparison_scenes(&dir.path().join("comparison")).unwrap();
    for (set, files) in [("parts", parts), ("comparison", comparison)] {
        for fresh in files {
            let name = fresh.file_name().unwrap().to_str().unwrap().to_string();
            let committed = fixture(&format!("{set}/{name}"));
            assert_eq!(
                std::fs::read(&fresh).unwrap(),
                std::fs::read(&committed).unwrap_or_default(),
                "{} differs from its generator: run `edgeflux fixtures fixtures/{set}{}`",
                committed.display(),
                if set == "comparison" {
                    " --comparison"
                } else {
                    ""
                }
            );
            checked += 1;
        }
    }
    assert!(checked >= 11, "checked {checked} fixtures");
}

/// A relative default radius over an assembly merged into one mesh comes
/// from the whole assembly's diagonal: too large for its parts, so most
/// fillets are clamped to their faces, and annotate says so (with the way
/// out). A radius that fits them, or a single part, gets no such warning.
#[test]
fn a_default_radius_too_large_for_the_parts_is_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(&[&"fixtures", &dir.path(), &"--assembly", &"10000"]);
    let assembly = dir.path().join("assembly_10000.glb");
    let out = dir.path().join("a.glb");
    let narrower = "fillets were made narrower to fit their faces";
    let o = run(&[&"annotate", &assembly, &"-o", &out]);
    assert!(o.status.success(), "{}", show(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains(narrower) && stderr.contains("--radius"),
        "{stderr}"
    );
    // The count in the warning is the summary's clamped count.
    let clamped = String::from_utf8_lossy(&o.stdout)
        .split(" radii clamped")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .map(str::to_owned)
        .unwrap();
    assert!(stderr.contains(&format!(": {clamped} of ")), "{stderr}");
    for args in [
        vec![assembly.clone(), "--radius".into(), "0.001".into()],
        vec![fixture("parts/spur_gear.glb")],
    ] {
        let mut all: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&"annotate"];
        all.extend(args.iter().map(|a| a as &dyn AsRef<std::ffi::OsStr>));
        all.extend([&"-o" as &dyn AsRef<std::ffi::OsStr>, &out]);
        let o = run(&all);
        assert!(o.status.success(), "{}", show(&o));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains(narrower), "{args:?}: {stderr}");
    }
}
