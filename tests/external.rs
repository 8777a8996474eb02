//! Checks against external ground truth: Blender's own sharp-edge selection
//! (bpy) and Khronos' glTF-Validator (node). Without the tools these skip
//! loudly; `bash tests/run.sh` installs them and makes them required.

mod util;

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;
use util::*;

fn bpy_python() -> Option<PathBuf> {
    std::env::var_os("EDGEFLUX_BPY_PYTHON")
        .map(PathBuf::from)
        .filter(|p| p.exists())
}

/// Run plugins/blender/sharp_edges.py on `files` at `angle`.
fn blender_sharp(python: &PathBuf, files: &[PathBuf], angle: f64) -> Value {
    let out = Command::new(python)
        .arg(root().join("plugins/blender/sharp_edges.py"))
        .args(files)
        .arg("--angle")
        .arg(angle.to_string())
        .output()
        .expect("run bpy");
    assert!(
        out.status.success(),
        "sharp_edges.py failed:\n{}",
        show(&out)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("EDGEFLUX-JSON "))
        .unwrap_or_else(|| panic!("no result line from sharp_edges.py:\n{}", show(&out)));
    serde_json::from_str(line).expect("JSON from sharp_edges.py")
}

/// On every fixture, our feature edges by angle alone (`--ignore-normals`)
/// equal what Blender's `edges_select_sharp` selects at the same angle after
/// merging by distance, and BMesh's convexity agrees with ours. Exact:
/// counts are integers and the fixtures have no edge near the threshold.
/// By default, with the file's normals, those edges are the features and
/// the smooth-shaded ones together.
#[test]
fn feature_edges_agree_with_blender() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let files = fixture_scenes(10);
    for angle in [30.0, 50.0] {
        let blender = blender_sharp(&python, &files, angle);
        let dir = tempfile::tempdir().unwrap();
        let mut compared = 0;
        for file in &files {
            let out = dir.path().join(format!(
                "{}.glb",
                file.file_stem().unwrap().to_str().unwrap()
            ));
            let angle_arg = angle.to_string();
            run_ok(&[&"annotate", file, &"-o", &out, &"--angle", &angle_arg]);
            let e = &inspect(&out)["edges"];
            let with_normals = ["convex", "concave", "smooth_shaded"]
                .map(|k| e[k].as_u64().unwrap())
                .iter()
                .sum::<u64>();
            run_ok(&[
                &"annotate",
                file,
                &"-o",
                &out,
                &"--angle",
                &angle_arg,
                &"--ignore-normals",
            ]);
            let ours = inspect(&out);
            let theirs = &blender[file.to_str().unwrap()];
            let e = &ours["edges"];
            let sharp = e["convex"].as_u64().unwrap() + e["concave"].as_u64().unwrap();
            assert_eq!(e["smooth_shaded"], 0, "{}", file.display());
            assert_eq!(sharp, with_normals, "{} at {angle}°", file.display());
            assert_eq!(
                sharp,
                theirs["sharp"].as_u64().unwrap(),
                "{} at {angle}°: ours {e}, Blender {theirs}",
                file.display()
            );
            assert_eq!(
                e["convex"],
                theirs["convex"],
                "{} at {angle}°: convex",
                file.display()
            );
            assert_eq!(
                e["concave"],
                theirs["concave"],
                "{} at {angle}°: concave",
                file.display()
            );
            compared += 1;
        }
        assert_eq!(compared, files.len());
    }
}

/// Annotated outputs, in both formats, pass Khronos' glTF-Validator with no
/// errors (warnings are reported by the tool but allowed).
#[test]
fn annotated_files_pass_the_gltf_validator() {
    let Some(modules) = std::env::var_os("EDGEFLUX_NODE_MODULES")
        .map(PathBuf::from)
        .filter(|p| p.join("gltf-validator").exists())
    else {
        return skip_or_fail("gltf-validator (EDGEFLUX_NODE_MODULES)");
    };
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for (i, file) in fixture_scenes(10).iter().enumerate() {
        for ext in ["glb", "gltf"] {
            let out = dir.path().join(format!("f{i}.{ext}"));
            run_ok(&[&"annotate", file, &"-o", &out]);
            outputs.push(out);
        }
    }
    let out = Command::new("node")
        .arg(root().join("tests/tools/validate.cjs"))
        .args(&outputs)
        .env("NODE_PATH", &modules)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let reports: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("validator JSON line"))
        .collect();
    assert_eq!(reports.len(), outputs.len(), "{}", show(&out));
    for r in &reports {
        assert_eq!(r["errors"], 0, "validator errors: {r}");
    }
    assert!(out.status.success(), "{}", show(&out));
}

/// The stored extras of every annotated fixture validate against the JSON
/// Schema kept in schema/ (checked with Python's jsonschema).
#[test]
fn stored_extras_follow_the_json_schema() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("Python with jsonschema (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for (i, file) in fixture_scenes(10).iter().enumerate() {
        let out = dir.path().join(format!("f{i}.gltf"));
        run_ok(&[&"annotate", file, &"-o", &out]);
        outputs.push(out);
    }
    let script = r#"
import json, sys, jsonschema
schema = json.load(open(sys.argv[1]))
jsonschema.Draft202012Validator.check_schema(schema)
checked = 0
for f in sys.argv[2:]:
    doc = json.load(open(f))
    for i, mesh in enumerate(doc["meshes"]):
        jsonschema.validate(mesh["extras"]["edgeflux_v1"], schema, cls=jsonschema.Draft202012Validator)
        checked += 1
print("checked", checked)
"#;
    let out = Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(root().join("schema/edgeflux_v1.schema.json"))
        .args(&outputs)
        .output()
        .expect("run python");
    assert!(
        out.status.success(),
        "schema validation failed:\n{}",
        show(&out)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let n: usize = stdout
        .trim()
        .trim_start_matches("checked ")
        .parse()
        .unwrap_or(0);
    assert!(
        n >= outputs.len(),
        "validated {n} meshes for {} files",
        outputs.len()
    );
}

/// Our EXR reads correctly in OpenEXR's own library (the `OpenEXR` Python
/// package): every layer's channels, at the right size, with the same
/// values; and Blender opens it as a multilayer image whose passes are our
/// layers.
#[test]
fn rendered_exr_reads_in_openexr_and_blender() {
    let Some(python) = bpy_python() else {
        return skip_or_fail("Python with OpenEXR and bpy (EDGEFLUX_BPY_PYTHON)");
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cube.exr");
    let (w, h) = (64, 48);
    run_ok(&[
        &"render",
        &fixture("comparison/cube_four_lights.glb"),
        &"-o",
        &out,
        &"--width",
        &w.to_string(),
        &"--height",
        &h.to_string(),
        &"-q",
    ]);
    let o = Command::new(&python)
        .arg(root().join("tests/tools/check_exr.py"))
        .arg(&out)
        .arg(w.to_string())
        .arg(h.to_string())
        .output()
        .expect("run python");
    assert!(o.status.success(), "check_exr.py failed:\n{}", show(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("EDGEFLUX-JSON "))
        .unwrap_or_else(|| panic!("no result line:\n{}", show(&o)));
    let v: Value = serde_json::from_str(line).unwrap();
    assert_eq!(v["size_ok"], true, "{v}");
    for layer in [
        "face",
        "edge",
        "composite",
        "depth.Z",
        "normal.X",
        "faceid",
        "edgeid",
    ] {
        assert!(
            v["channels"].get(layer).is_some(),
            "OpenEXR misses {layer}: {v}"
        );
    }
    assert_eq!(v["channels"]["edge"]["shape"][2], 4, "edge has RGBA: {v}");
    assert_eq!(
        v["channels"]["composite"]["shape"][2], 4,
        "composite has RGBA: {v}"
    );
    assert_eq!(v["channels"]["face"]["dtype"], "float32");
    // The same composite total as our own reader sees.
    let ours = edgeflux::compare::read_channels(&out).unwrap();
    let total: f64 = ["composite.R", "composite.G", "composite.B"]
        .iter()
        .map(|c| ours.by_name[*c].iter().map(|&x| x as f64).sum::<f64>())
        .sum();
    let theirs = v["composite_sum"].as_f64().unwrap();
    assert!(
        (total - theirs).abs() <= 1e-6 * total.abs(),
        "{total} vs {theirs}"
    );
    assert_eq!(v["blender"]["type"], "MULTILAYER", "{v}");
    let passes: Vec<&str> = v["blender"]["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    for layer in ["face", "edge", "composite"] {
        assert!(
            passes.contains(&layer),
            "Blender's passes {passes:?} lack {layer}"
        );
    }
}
