//! `edgeflux render` against Cycles ground truth and on bad input.
//!
//! The comparison test renders every scene of
//! `fixtures/comparison/scenes.json` at its resolution and measures our
//! face, edge and composite layers against the committed Cycles references
//! (`plugins/blender/reference.py`, noise recorded in each reference.json)
//! with the tolerances of the issues: face flux 1% and relative RMSE 3%;
//! edge flux 3%, band flux 5% on edges with at least 1% of the flux and
//! per-pixel RMSE 10% (3×3-blurred for the scenes marked subpixel); composite MAE
//! 2% of its mean. Each reference's measured noise is held under the
//! bounds of scenes.json, set below these tolerances (suite.py check). A
//! check a build does not yet meet goes in KNOWN_FAILURES, with its
//! measured value printed; every other check is asserted. The list is
//! empty: every check holds. The edge and composite checks are then run
//! again with the corners' pixels included (the reference's masks off),
//! which the corner patches make hold, except on scenes whose reference
//! has no exact corner (CORNERS_WITHOUT_EXACT_REFERENCE): printed there,
//! not asserted.

mod util;

use std::path::PathBuf;

use edgeflux::compare::{compare, CompareOptions, Layer};
use edgeflux::render::{render, write_frame, CameraChoice, RenderOptions};
use edgeflux::ReadOptions;
use serde_json::Value;
use util::*;

/// (scene, layer, check): not met yet, and why (see the README's status).
const KNOWN_FAILURES: &[(&str, &str, &str, &str)] = &[];

/// Scenes whose Cycles reference has no exact corner patch, so that the
/// checks with the corners' pixels included (no reference masks) are
/// printed but not asserted, and why.
const CORNERS_WITHOUT_EXACT_REFERENCE: &[(&str, &str)] = &[
    (
        "hex_prism",
        "its corners join 60° and 90° fillets: Blender's patch there is built from elliptic profiles and the harness makes only the fillets exact, so our rolling-ball patch has no exact reference",
    ),
    (
        "angle_sweep",
        "its corners join fillets of 30°, 60°, 105°, 120° and 150° with 90° rims: Blender's patch there is built from elliptic profiles and the harness makes only the fillets exact, so our rolling-ball patch has no exact reference",
    ),
    (
        "l_bracket_sun",
        "its two vertices on the concave edge are saddle patches, the rolling ball's torus round the cove; Blender's Bevel builds another surface there (its vertices up to 0.20 r off the torus, 0.13 r on average) and the harness makes only the fillets exact, so the saddles have no exact reference",
    ),
];

fn known(scene: &str, layer: &str, check: &str) -> Option<&'static str> {
    KNOWN_FAILURES
        .iter()
        .find(|k| k.0 == scene && k.1 == layer && k.2 == check)
        .map(|k| k.3)
}

/// A failed check: printed in the table with its excuse (a label and a
/// reason), or else a failure.
fn record(
    table: &mut String,
    failures: &mut Vec<String>,
    what: &str,
    check: &edgeflux::compare::Check,
    excuse: Option<(&str, &str)>,
) {
    match excuse {
        Some((label, why)) => table.push_str(&format!(
            "    {label} {}: {:.4} > {} ({why})\n",
            check.name, check.value, check.tolerance
        )),
        None => failures.push(format!(
            "{what}: {} = {:.5} > {}",
            check.name, check.value, check.tolerance
        )),
    }
}

/// One line of the comparison table.
fn metrics_row(name: &str, layer: Layer, m: &edgeflux::compare::Metrics, note: &str) -> String {
    format!(
        "{name:18} {:9} flux {:+.4} rmse {:.4} (3×3 {:.4}) mae {:.4}{note}\n",
        layer.name(),
        m.flux_ratio - 1.0,
        m.rel_rmse,
        m.rel_rmse_blur3,
        m.rel_mae
    )
}

#[test]
fn layers_match_cycles_on_every_comparison_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scenes: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("comparison/scenes.json")).unwrap())
            .unwrap();
    let mut failures = Vec::new();
    let mut table = String::new();
    for (name, spec) in scenes["scenes"].as_object().unwrap() {
        let file = fixture(&format!("comparison/{}", spec["scene"].as_str().unwrap()));
        let references = fixture(&format!("comparison/references/{name}"));
        let options = RenderOptions {
            width: spec["width"].as_u64().unwrap() as usize,
            height: spec["height"].as_u64().unwrap() as usize,
            quiet: true,
            ..Default::default()
        };
        let loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
        let frame = render(&loaded, &options).unwrap();
        let out = dir.path().join(format!("{name}.exr"));
        write_frame(&frame, &out, &options).unwrap();
        // Fillets under a pixel wide: the per-pixel RMSE after a 3×3 blur.
        let subpixel = spec["subpixel"].as_bool().unwrap_or(false);
        // With the corners' pixels included: the edge and composite layers
        // against the whole reference, corner patches and all.
        for layer in [Layer::Edge, Layer::Composite] {
            let mut o = CompareOptions::new(layer);
            o.tolerances.subpixel = subpixel;
            o.reference_masks = false;
            let c = compare(&out, &references, &o).unwrap();
            table.push_str(&metrics_row(name, layer, &c.metrics, "  corners included"));
            let inexact = CORNERS_WITHOUT_EXACT_REFERENCE
                .iter()
                .find(|k| k.0 == name)
                .map(|k| ("no exact corner reference,", k.1));
            let what = format!("{name} {} with corners", layer.name());
            for check in c.checks.iter().filter(|c| !c.ok) {
                record(&mut table, &mut failures, &what, check, inexact);
            }
        }
        for layer in Layer::ALL {
            let mut o = CompareOptions::new(layer);
            o.tolerances.subpixel = subpixel;
            let c = compare(&out, &references, &o).unwrap();
            table.push_str(&metrics_row(name, layer, &c.metrics, ""));
            for check in &c.checks {
                let key = if check.name.starts_with("edge ") {
                    "band"
                } else if check.name.starts_with("total flux") {
                    "flux"
                } else if check.name.starts_with("relative RMSE") {
                    "rel_rmse"
                } else {
                    "rel_mae"
                };
                if check.ok {
                    continue;
                }
                let excuse = known(name, layer.name(), key).map(|why| ("KNOWN FAILURE", why));
                let what = format!("{name} {}", layer.name());
                record(&mut table, &mut failures, &what, check, excuse);
            }
        }
    }
    eprintln!("\n{table}");
    assert!(
        failures.is_empty(),
        "tolerances failed:\n{}",
        failures.join("\n")
    );
}

/// The textured comparison scene against its committed Cycles reference
/// (`fixtures/comparison/references/textured_plastic`, rendered by
/// `suite.py render textured_plastic` with the settings in its
/// reference.json: 320×240, face 1024, edge 65536, full 4096 samples,
/// seed 1), with the issue tolerances: face flux 1% and RMSE 3%, edge
/// flux 3%, band flux 5% and per-pixel RMSE 10%, composite MAE 2%,
/// corners masked and included. It is not in scenes.json, whose suite
/// check would refuse it: its edge layer's recorded per-pixel noise is 7.5%
/// (13.5% at 8192 samples, 8.3% at 32768: it stopped falling as 1/√N),
/// over the suite's bound of 7%, and 92% of it lies in ten pixels of one
/// bright highlight (its 3×3-blurred noise is 1.5%). So its edge RMSE
/// check here has less margin over the reference's noise than the other
/// scenes'.
#[test]
fn textured_plastic_matches_cycles() {
    let dir = tempfile::tempdir().unwrap();
    let file = fixture("comparison/textured_plastic.glb");
    let references = fixture("comparison/references/textured_plastic");
    let recorded: Value =
        serde_json::from_str(&std::fs::read_to_string(references.join("reference.json")).unwrap())
            .unwrap();
    assert_eq!(
        recorded["spp"]["edge"], 65536,
        "the reference this test was measured on"
    );
    let options = RenderOptions {
        width: 320,
        height: 240,
        quiet: true,
        ..Default::default()
    };
    let loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    let frame = render(&loaded, &options).unwrap();
    let out = dir.path().join("textured_plastic.exr");
    write_frame(&frame, &out, &options).unwrap();
    let mut failures = Vec::new();
    for masks in [true, false] {
        for layer in Layer::ALL {
            if !masks && layer == Layer::Face {
                continue;
            }
            let mut o = CompareOptions::new(layer);
            o.reference_masks = masks;
            let c = compare(&out, &references, &o).unwrap();
            let note = if masks { "" } else { "  corners included" };
            eprint!(
                "{}",
                metrics_row("textured_plastic", layer, &c.metrics, note)
            );
            for check in c.checks.iter().filter(|c| !c.ok) {
                failures.push(format!(
                    "{} {note}: {} = {:.5} > {}",
                    layer.name(),
                    check.name,
                    check.value,
                    check.tolerance
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "tolerances failed:\n{}",
        failures.join("\n")
    );
}

fn cube() -> PathBuf {
    fixture("comparison/cube_four_lights.glb")
}

fn small(quiet: bool) -> RenderOptions {
    RenderOptions {
        width: 96,
        height: 72,
        quiet,
        ..Default::default()
    }
}

/// The multithreaded render is bit-identical to the single-threaded one.
#[test]
fn thread_count_does_not_change_the_image() {
    let loaded = edgeflux::load(&cube(), &ReadOptions::default()).unwrap();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&loaded, &small(true)).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.face.radiance, b.face.radiance);
    assert_eq!(a.edge.radiance, b.edge.radiance);
    assert_eq!(a.edge.coverage, b.edge.coverage);
    assert_eq!(a.composite, b.composite);
    assert!(
        a.edge.radiance.iter().any(|p| p[0] > 0.0),
        "the edges are lit"
    );
}

/// Layers and channels as the interface promises, readable by our reader.
#[test]
fn exr_has_the_promised_layers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cube.exr");
    run_ok(&[
        &"render",
        &cube(),
        &"-o",
        &out,
        &"--width",
        &"64",
        &"--height",
        &"48",
        &"-q",
    ]);
    let ch = edgeflux::compare::read_channels(&out).unwrap();
    for name in [
        "face.R",
        "face.G",
        "face.B",
        "edge.R",
        "edge.G",
        "edge.B",
        "edge.A",
        "composite.R",
        "composite.G",
        "composite.B",
        "composite.A",
        "depth.Z",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "faceid",
        "edgeid",
    ] {
        assert!(ch.by_name.contains_key(name), "missing {name}");
    }
    assert_eq!(ch.types["face.R"], "f32");
    assert_eq!(ch.types["faceid"], "u32");
    run_ok(&[
        &"render",
        &cube(),
        &"-o",
        &out,
        &"--width",
        &"64",
        &"--height",
        &"48",
        &"-q",
        &"--half",
    ]);
    assert_eq!(
        edgeflux::compare::read_channels(&out).unwrap().types["edge.R"],
        "f16"
    );
}

/// An unannotated input is annotated in memory, and the command says so;
/// PNG previews and the contact sheet are written.
#[test]
fn unannotated_input_is_annotated_in_memory_with_previews() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.exr");
    let png = dir.path().join("png");
    let stdout = run_ok(&[
        &"render",
        &fixture("parts/box.gltf"),
        &"-o",
        &out,
        &"--width",
        &"80",
        &"--height",
        &"60",
        &"--png",
        &png,
    ]);
    assert!(stdout.contains("annotated in memory"), "{stdout}");
    assert!(
        stdout.contains("triangles") && stdout.contains("lights"),
        "{stdout}"
    );
    for f in ["face.png", "edge.png", "composite.png", "contact.png"] {
        assert!(png.join(f).exists(), "{f}");
    }
}

#[test]
fn bad_requests_get_clear_errors_and_leave_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.exr");
    let check = |args: &[&dyn AsRef<std::ffi::OsStr>], code: i32, needle: &str| {
        let o = run(args);
        assert_eq!(o.status.code(), Some(code), "{}", show(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "expected '{needle}' in: {err}");
    };
    check(
        &[&"render", &cube(), &"-o", &out, &"--camera", &"7"],
        2,
        "has 1 camera",
    );
    check(
        &[&"render", &cube(), &"-o", &out, &"--camera", &"Nope"],
        2,
        "no camera of that name",
    );
    check(
        &[&"render", &cube(), &"-o", &out, &"--width", &"0"],
        2,
        "between 1 and 16384",
    );
    check(
        &[&"render", &cube(), &"-o", &out, &"--height", &"100000"],
        2,
        "between 1 and 16384",
    );
    let nowhere = dir.path().join("missing/dir/x.exr");
    check(
        &[&"render", &cube(), &"-o", &nowhere, &"-q"],
        1,
        "does not exist",
    );
    // A directory in place of the output file: cannot be written, and no
    // temporary file is left beside it.
    let blocked = dir.path().join("blocked.exr");
    std::fs::create_dir(&blocked).unwrap();
    check(
        &[
            &"render",
            &cube(),
            &"-o",
            &blocked,
            &"--width",
            &"32",
            &"--height",
            &"24",
            &"-q",
        ],
        1,
        "cannot write",
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        left.iter().all(|n| !n.contains(".tmp")),
        "left behind: {left:?}"
    );
    assert!(!out.exists());
}

/// A camera that looks away from the geometry renders an empty image, with
/// a warning that says why.
#[test]
fn nothing_in_view_is_a_warning() {
    let loaded = edgeflux::load(&cube(), &ReadOptions::default()).unwrap();
    let mut loaded = loaded;
    // Turn the camera node around (rotate 180° about Y).
    let cam_node = loaded
        .document
        .root
        .nodes
        .iter()
        .position(|n| n.camera.is_some())
        .unwrap();
    let q = loaded.document.root.nodes[cam_node].rotation.unwrap().0;
    let turned = glam::Quat::from_array(q) * glam::Quat::from_rotation_y(std::f32::consts::PI);
    loaded.document.root.nodes[cam_node].rotation =
        Some(gltf::json::scene::UnitQuaternion(turned.to_array()));
    let frame = render(&loaded, &small(true)).unwrap();
    assert!(frame.face.coverage.iter().all(|&c| c == 0.0));
    assert!(
        frame
            .summary
            .warnings
            .iter()
            .any(|w| w.contains("no geometry is in view")),
        "{:?}",
        frame.summary.warnings
    );
    let _ = CameraChoice::First;
}

/// The largest difference between two layers' pixels, as a fraction of
/// the first layer's brightest pixel.
fn largest_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let peak = a.iter().flatten().fold(0.0f32, |m, &v| m.max(v.abs())) as f64;
    assert!(peak > 0.0, "the layer is lit");
    let diff = a
        .iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0f32, |m, (x, y)| m.max((x - y).abs())) as f64;
    diff / peak
}

/// A part wound inside out (as mirrored CAD parts and meshes with flipped
/// faces come) is the same part: annotated, its ridges are convex and its
/// cove concave with outward normals, and it renders as the part does.
/// Likewise a part placed by a mirroring node (scale −1 along x) renders as
/// the part mirrored in its data. The tolerance, 1e-6 of each layer's
/// brightest pixel, is round-off: both pairs have the same triangles and
/// edges in the world (the mirrored ones reached through other arithmetic).
#[test]
fn inside_out_and_mirrored_parts_render_as_the_part() {
    let dir = tempfile::tempdir().unwrap();
    let options = RenderOptions {
        width: 160,
        height: 120,
        quiet: true,
        ..Default::default()
    };
    let scene = |name: &str| {
        edgeflux::parts::comparison_scenes()
            .into_iter()
            .find(|(n, _)| *n == name)
            .unwrap()
            .1
    };
    let write = |spec: &edgeflux::parts::SceneSpec, name: &str| {
        let path = dir.path().join(name);
        edgeflux::parts::write_scene(spec, &path).unwrap();
        edgeflux::load(&path, &ReadOptions::default()).unwrap()
    };
    let same = |what: &str, a: &edgeflux::render::Frame, b: &edgeflux::render::Frame| {
        for (layer, x, y) in [
            ("face", &a.face.radiance, &b.face.radiance),
            ("edge", &a.edge.radiance, &b.edge.radiance),
        ] {
            let d = largest_difference(x, y);
            println!("{what}: {layer} layers differ by {d:.2e} of the peak");
            assert!(
                d <= 1e-6,
                "{what}: {layer} layers differ by {d:.2e} of the peak"
            );
        }
    };

    let bracket = scene("l_bracket_sun");
    let mut inside_out = bracket.clone();
    for t in inside_out.mesh.indices.chunks_mut(3) {
        t.swap(1, 2);
    }
    for n in &mut inside_out.mesh.normals {
        *n = -*n;
    }
    let (a, b) = (
        write(&bracket, "bracket.glb"),
        write(&inside_out, "inside_out.glb"),
    );
    let annotation = |loaded: &edgeflux::load::Loaded| {
        let ann = edgeflux::annotate(loaded, &edgeflux::AnnotateOptions::default()).unwrap();
        let c = ann.meshes[0].counts;
        (c.convex, c.concave)
    };
    assert_eq!(annotation(&b), annotation(&a));
    assert_eq!(
        annotation(&a),
        (17, 1),
        "the bracket's 17 ridges and its cove"
    );
    same(
        "inside out",
        &render(&a, &options).unwrap(),
        &render(&b, &options).unwrap(),
    );

    // The box mirrored by its node, against the box mirrored in its data
    // (x → 1 − x, wound back outward): the same triangles in the world.
    let cube = scene("cube_four_lights");
    let mut by_data = cube.clone();
    for p in &mut by_data.mesh.positions {
        p.x = 1.0 - p.x;
    }
    for n in &mut by_data.mesh.normals {
        n.x = -n.x;
    }
    for t in by_data.mesh.indices.chunks_mut(3) {
        t.swap(1, 2);
    }
    let by_data = write(&by_data, "by_data.glb");
    let mut by_node = write(&cube, "cube.glb");
    let node = by_node
        .document
        .root
        .nodes
        .iter()
        .position(|n| n.mesh.is_some())
        .unwrap();
    let node = &mut by_node.document.root.nodes[node];
    assert!(node.translation.is_none() && node.scale.is_none());
    node.translation = Some([1.0, 0.0, 0.0]);
    node.scale = Some([-1.0, 1.0, 1.0]);
    same(
        "mirrored",
        &render(&by_data, &options).unwrap(),
        &render(&by_node, &options).unwrap(),
    );
}

/// A primitive without a material renders as Blender and Cycles render
/// it: Blender's importer leaves it without a material, and Cycles shades
/// it with its default surface, a Diffuse BSDF of colour 0.8
/// (`plugins/blender/measure_cycles.py default-surface` measures Cycles
/// at 0.8/π · E cos θ to 4e-7). A box under a sun of 683 lux (E = 1 W/m²
/// in Blender's units) at 30° from its top: the pixels inside each lit
/// face hold 0.8/π · cos θ, where cos θ = n·l, to round-off (1e-5
/// relative: f32 buffers and the ray-traced shadow test, which a face
/// facing the sun always passes), the lit faces being its top and its +x
/// side. A Lambert fillet has no specular lobe, so the edge layer is black
/// though its coverage is not; the fillets' diffuse light is in the
/// composite. The render says which material it used.
#[test]
fn a_primitive_without_a_material_is_cycles_default_surface() {
    use edgeflux::parts::{box_part, write_scene, Light, SceneSpec};
    let dir = tempfile::tempdir().unwrap();
    let tilt = 30f32.to_radians();
    let mut spec = SceneSpec::new("plain box", box_part(glam::Vec3::new(1.0, 0.6, 0.8)));
    // The light travels along `direction`: down and towards −x.
    spec.lights = vec![Light::Directional {
        direction: glam::Vec3::new(-tilt.sin(), -tilt.cos(), 0.0),
        lux: 683.0,
    }];
    let path = dir.path().join("plain_box.glb");
    write_scene(&spec, &path).unwrap();
    let mut loaded = edgeflux::load(&path, &ReadOptions::default()).unwrap();
    for mesh in &mut loaded.meshes {
        for prim in &mut mesh.primitives {
            prim.material = None;
        }
    }
    let options = RenderOptions {
        width: 160,
        height: 120,
        quiet: true,
        ..Default::default()
    };
    let frame = render(&loaded, &options).unwrap();
    assert!(
        frame
            .summary
            .warnings
            .iter()
            .any(|w| w.contains("no material") && w.contains("default surface")),
        "{:?}",
        frame.summary.warnings
    );
    let lambert = |cos: f32| 0.8 * cos as f64 / std::f64::consts::PI;
    for (face, cos) in [("top", tilt.cos()), ("+x side", tilt.sin())] {
        let want = lambert(cos);
        let inside = frame
            .face
            .radiance
            .iter()
            .zip(&frame.face.coverage)
            .filter(|(p, &c)| c == 1.0 && p.iter().all(|&v| (v as f64 - want).abs() <= 1e-5 * want))
            .count();
        println!("{face}: {inside} pixels at 0.8 cos θ/π = {want:.6}");
        assert!(inside >= 200, "{face}: only {inside} pixels at {want}");
    }
    // Every covered pixel lies between the dark side (0) and the top.
    let top = lambert(tilt.cos()) * (1.0 + 1e-5);
    assert!(frame
        .face
        .radiance
        .iter()
        .flatten()
        .all(|&v| v >= 0.0 && v as f64 <= top));
    assert!(frame.edge.coverage.iter().any(|&c| c > 0.0));
    assert!(frame.edge.radiance.iter().flatten().all(|&v| v == 0.0));
    assert!(frame.edge.diffuse.iter().flatten().any(|&v| v > 0.0));
}

/// Material extensions that Blender's importer turns into Principled BSDF
/// inputs we render: KHR_materials_ior's `ior` is the dielectric layer's
/// IOR (against a Cycles face reference of spot_dielectric at IOR 2.2, 512
/// spp, flux 1.00000 and RMSE 0.28%, where IOR 1.5 gave +10% and 19%), and
/// KHR_materials_emissive_strength scales the emissive factor. An IOR we
/// cannot render is a warning that names it, and the others are reported
/// as not rendered.
#[test]
fn material_extensions_become_what_blender_builds() {
    use edgeflux::render::scene::build;
    let file = fixture("comparison/spot_dielectric.glb");
    let mut loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    let material = loaded.document.json.pointer_mut("/materials/0").unwrap();
    material["emissiveFactor"] = serde_json::json!([0.5, 0.25, 0.0]);
    material["extensions"] = serde_json::json!({
        "KHR_materials_ior": { "ior": 2.2 },
        "KHR_materials_emissive_strength": { "emissiveStrength": 4.0 },
        "KHR_materials_clearcoat": { "clearcoatFactor": 1.0 },
    });
    let warned = |scene: &edgeflux::render::scene::Scene, what: &str, says: &str| {
        scene
            .warnings
            .iter()
            .any(|w| w.contains(what) && w.contains(says))
    };
    let scene = build(&loaded, None, &CameraChoice::First, 64, 48).unwrap();
    let m = &scene.materials[0];
    assert_eq!(m.ior, 2.2);
    assert_eq!(m.emission, [2.0, 1.0, 0.0]);
    assert!(
        warned(&scene, "KHR_materials_clearcoat", "not rendered"),
        "{:?}",
        scene.warnings
    );
    assert!(!warned(&scene, "KHR_materials_ior", ""));

    let material = loaded.document.json.pointer_mut("/materials/0").unwrap();
    material["extensions"] = serde_json::json!({ "KHR_materials_ior": { "ior": 0.5 } });
    let scene = build(&loaded, None, &CameraChoice::First, 64, 48).unwrap();
    assert_eq!(scene.materials[0].ior, edgeflux::shade::principled::IOR);
    assert!(
        warned(&scene, "KHR_materials_ior.ior", "0.5"),
        "{:?}",
        scene.warnings
    );
}

/// Textures as the scene reads them: the material at a point is its
/// factors times the texture there, a fillet takes the mean of its two
/// faces at its edge's midpoint, and bad texture data is reported (a
/// texture that cannot be decoded, a missing TEXCOORD) or refused with its
/// place (a TEXCOORD of the wrong length), never a panic.
#[test]
fn textures_are_read_where_blender_reads_them_and_bad_ones_are_reported() {
    use edgeflux::render::scene::build;
    let file = fixture("comparison/textured_plastic.glb");
    let loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    let scene = build(&loaded, None, &CameraChoice::First, 64, 48).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    // The checker's two colours (sRGB 230, 120, 40 and 40, 150, 170)
    // at texel centres: u, v at (k + ½)/8 of a repeat, 1.5 repeats a unit.
    let srgb = |c: f64| edgeflux::render::texture::srgb_to_linear(c / 255.0);
    let orange = [srgb(230.0), srgb(120.0), srgb(40.0)];
    let teal = [srgb(40.0), srgb(150.0), srgb(170.0)];
    let mut seen = [false; 2];
    for (t, tri) in scene.triangles.iter().enumerate() {
        let uv = |i: u32| scene.texcoords[0][i as usize];
        let [a, b, c] = tri.map(uv);
        // Barycentric (u, v) of the first texel centre inside the triangle.
        for (k, l) in (0..12).flat_map(|k| (0..12).map(move |l| (k, l))) {
            let p = [(k as f32 + 0.5) / 8.0, (l as f32 + 0.5) / 8.0];
            let (e1, e2) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
            let d = [p[0] - a[0], p[1] - a[1]];
            let det = e1[0] * e2[1] - e1[1] * e2[0];
            let (u, v) = (
                (d[0] * e2[1] - d[1] * e2[0]) / det,
                (e1[0] * d[1] - e1[1] * d[0]) / det,
            );
            if u < 0.01 || v < 0.01 || u + v > 0.99 {
                continue;
            }
            let m = scene.material_at(0, t as u32, u as f64, v as f64).unwrap();
            let want = if (k + l) % 2 == 0 { orange } else { teal };
            for ch in 0..3 {
                assert!(
                    (m.base_color[ch] - want[ch]).abs() < 1e-5,
                    "{:?} {want:?}",
                    m.base_color
                );
            }
            assert!(
                (m.roughness - 102.0 / 255.0).abs() < 1e-6,
                "green is roughness"
            );
            assert_eq!(m.metallic, 0.0, "blue times the metallic factor");
            seen[(k + l) % 2] = true;
        }
    }
    assert_eq!(seen, [true; 2]);
    // Every fillet has a
    // material of its own textured roughness and its faces' mean colour.
    let frame_scene = {
        let stored = edgeflux::stored::read_stored(&loaded.document)
            .unwrap()
            .unwrap();
        build(&loaded, Some(&stored), &CameraChoice::First, 64, 48).unwrap()
    };
    assert_eq!(frame_scene.edges.len(), 12);
    for e in &frame_scene.edges {
        let m = &frame_scene.materials[e.material as usize];
        assert!(e.material as usize > 2, "a material of its own");
        assert_eq!(
            e.textured_material,
            Some(0),
            "the edge pass reads the textures"
        );
        // Each unit edge runs across 1.5 repeats of 8 texels on either face.
        let texels = frame_scene.texels_along(e, 0);
        assert!((texels - 12.0).abs() < 1e-4, "{texels}");
        assert!((m.roughness - 102.0 / 255.0).abs() < 1e-6);
        for ch in 0..3 {
            let (lo, hi) = (orange[ch].min(teal[ch]), orange[ch].max(teal[ch]));
            assert!(m.base_color[ch] >= lo - 1e-9 && m.base_color[ch] <= hi + 1e-9);
        }
    }

    let warned = |scene: &edgeflux::render::scene::Scene, what: &str| {
        scene.warnings.iter().any(|w| w.contains(what))
    };
    // An image that is not a PNG: reported, and the factors render.
    let mut broken = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    broken.document.json["images"][0]["bufferView"] = serde_json::json!(0);
    let scene = build(&broken, None, &CameraChoice::First, 64, 48).unwrap();
    assert!(
        warned(&scene, "textures[0]: images[0] cannot be decoded"),
        "{:?}",
        scene.warnings
    );
    assert_eq!(
        scene.material_at(0, 0, 0.2, 0.2).unwrap().base_color,
        [1.0; 3]
    );
    // No TEXCOORD_0: reported, read at (0, 0).
    let mut bare = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    bare.document.json["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("TEXCOORD_0");
    let scene = build(&bare, None, &CameraChoice::First, 64, 48).unwrap();
    assert!(
        warned(&scene, "TEXCOORD_0: missing"),
        "{:?}",
        scene.warnings
    );
    // An emissive texture: its colour times the emissive factor, as the
    // importer multiplies them into the Emission Color.
    let mut glowing = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    glowing.document.json["materials"][0]["emissiveTexture"] = serde_json::json!({ "index": 0 });
    glowing.document.json["materials"][0]["emissiveFactor"] = serde_json::json!([0.5, 0.25, 1.0]);
    let scene = build(&glowing, None, &CameraChoice::First, 64, 48).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    for t in 0..scene.triangles.len() as u32 {
        let m = scene.material_at(0, t, 0.3, 0.3).unwrap();
        for (k, factor) in [0.5, 0.25, 1.0].into_iter().enumerate() {
            let ratio = m.emission[k] / factor;
            assert!(
                (ratio - m.base_color[k]).abs() < 1e-12,
                "the base colour's texture, so the same colour: {:?} {:?}",
                m.emission,
                m.base_color
            );
        }
    }
    // Transparency that Cycles would render and we do not: reported. An
    // occlusion texture is not (Cycles ignores it too).
    for (mode, alpha, textured, reported) in [
        ("BLEND", 0.5, false, true),
        ("BLEND", 1.0, false, false),
        ("BLEND", 1.0, true, true),
        ("MASK", 0.4, false, true),
        ("MASK", 0.6, false, false),
    ] {
        let mut clear = edgeflux::load(&file, &ReadOptions::default()).unwrap();
        let material = &mut clear.document.json["materials"][0];
        material["alphaMode"] = serde_json::json!(mode);
        material["occlusionTexture"] = serde_json::json!({ "index": 1 });
        let pbr = &mut material["pbrMetallicRoughness"];
        pbr["baseColorFactor"] = serde_json::json!([1.0, 1.0, 1.0, alpha]);
        if !textured {
            pbr.as_object_mut().unwrap().remove("baseColorTexture");
        }
        let scene = build(&clear, None, &CameraChoice::First, 64, 48).unwrap();
        assert_eq!(
            warned(&scene, "materials[0].alphaMode"),
            reported,
            "{mode} {alpha} {textured}: {:?}",
            scene.warnings
        );
        assert!(!warned(&scene, "occlusion"), "{:?}", scene.warnings);
    }
    // A TEXCOORD_0 that is not one per vertex: refused, with its place.
    let mut short = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    short.document.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] =
        serde_json::json!(2);
    let err = build(&short, None, &CameraChoice::First, 64, 48)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("meshes[0].primitives[0].attributes.TEXCOORD_0"),
        "{err}"
    );
}

/// Vertex colours (COLOR_0) multiply the base colour as Blender's importer
/// wires them, stored as Blender stores them (sRGB bytes) and interpolated
/// as Cycles interpolates them (decoded corner colours, linearly); a file
/// material on a coloured primitive gets a variant of its own, as the
/// importer's; a colour accessor of the wrong shape is refused with its
/// place.
#[test]
fn vertex_colours_are_read_as_blender_stores_them() {
    use edgeflux::render::scene::build;
    use edgeflux::render::texture::{srgb_to_linear, vertex_colour_as_stored};
    // Measured in bpy 4.5 on an imported COLOR_0: linear 0.5, 0.2, 0.001,
    // 0.0031, 0.9, 1.2 are stored as the bytes 188, 124, 3, 10, 243, 255.
    for (linear, byte) in [
        (0.5, 188.0),
        (0.2, 124.0),
        (0.001, 3.0),
        (0.0031, 10.0),
        (0.9, 243.0),
        (1.2, 255.0),
        (-0.1, 0.0),
    ] {
        let want = srgb_to_linear(byte / 255.0);
        assert!(
            (vertex_colour_as_stored(linear) - want).abs() < 1e-12,
            "{linear}"
        );
    }
    let file = fixture("comparison/coloured_metal.glb");
    let loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    let scene = build(&loaded, None, &CameraChoice::First, 64, 48).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(scene.colours.len(), scene.positions.len());
    let m = scene.tri_material[0] as usize;
    assert!(
        m > 0,
        "the file's material on a coloured primitive: a variant"
    );
    assert!(scene.material_textures[m].vertex_colours);
    assert!(!scene.material_textures[0].vertex_colours);
    for (t, tri) in scene.triangles.iter().enumerate() {
        let (u, v) = (0.3, 0.2);
        let at = scene.material_at(m, t as u32, u, v).unwrap();
        // The generator's colour at each corner, as stored, interpolated.
        let colour = |i: u32| {
            let p = scene.positions[i as usize];
            [0.2 + 0.7 * p.x, 0.9 - 0.7 * p.y, 0.2 + 0.35 * (p.z + p.y)]
                .map(|c| vertex_colour_as_stored(c as f64))
        };
        let [a, b, c] = tri.map(colour);
        for ch in 0..3 {
            let want = (1.0 - u - v) * a[ch] + u * b[ch] + v * c[ch];
            assert!(
                (at.base_color[ch] - want).abs() < 1e-6,
                "triangle {t} channel {ch}: {} against {want}",
                at.base_color[ch]
            );
        }
    }
    // No material: the importer's default Principled BSDF of the colours.
    let mut bare = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    bare.meshes[0].primitives[0].material = None;
    let scene = build(&bare, None, &CameraChoice::First, 64, 48).unwrap();
    let m = scene.tri_material[0] as usize;
    let at = scene.material_at(m, 0, 0.0, 0.0).unwrap();
    let corner = scene.colours[scene.triangles[0][0] as usize];
    assert_eq!(at.base_color, corner.map(|c| c as f64));
    assert_eq!((at.metallic, at.roughness), (0.0, 0.5));
    // A colour accessor that is not RGB(A) (the indices, the UVs): refused.
    for accessor in [2, 3] {
        let mut wrong = edgeflux::load(&file, &ReadOptions::default()).unwrap();
        let attributes = &mut wrong.document.json["meshes"][0]["primitives"][0]["attributes"];
        attributes["COLOR_0"] = serde_json::json!(accessor);
        let err = build(&wrong, None, &CameraChoice::First, 64, 48)
            .err()
            .expect("refused")
            .to_string();
        assert!(
            err.contains("meshes[0].primitives[0].attributes.COLOR_0"),
            "{err}"
        );
    }
}

/// An emitting fillet shows its emission over the area it covers, as the
/// Cycles edge reference's fillets keep their material's emission: with
/// every light dark, each edge pixel holds the emission times the
/// fillet's coverage there, corner patches included.
#[test]
fn fillets_emit_over_their_coverage() {
    let file = fixture("comparison/textured_plastic.glb");
    let mut loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
    let json = &mut loaded.document.json;
    let emission = [0.3, 0.2, 0.25];
    json["materials"][0]["emissiveFactor"] = serde_json::json!(emission);
    for light in json["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array_mut()
        .unwrap()
    {
        light["intensity"] = serde_json::json!(0.0);
    }
    let frame = render(&loaded, &small(true)).unwrap();
    let mut checked = 0;
    for (rgb, &a) in frame.edge.radiance.iter().zip(&frame.edge.coverage) {
        if a <= 0.0 {
            assert_eq!(*rgb, [0.0; 3]);
            continue;
        }
        for c in 0..3 {
            // Float32 sums of each pixel's splats; the coverage is capped
            // at 1 where fillets overlap.
            let want = emission[c] * a as f64;
            assert!(
                (rgb[c] as f64 - want).abs() <= 1e-5 * want.max(1e-3) || a >= 1.0,
                "{rgb:?} for coverage {a}"
            );
        }
        checked += 1;
    }
    assert!(checked > 100, "{checked} edge pixels");
}

/// KHR_materials_specular's specularFactor k sets the dielectric layer's
/// IOR as Cycles adjusts it for the importer's Specular IOR Level k/2: F0
/// times k, and the IOR of that F0. Measured against Cycles on
/// spot_dielectric (IOR 2.2) at k = 0.3 and 1.9 (reference.py --spp-face
/// 128 --spp-edge 1024): face flux 0.99998 and RMSE 0.41%, edge flux
/// 1.0003 and RMSE 2.9%, for both; ignoring k, face flux 0.962 and 1.039.
#[test]
fn specular_factor_sets_the_ior_as_cycles_adjusts_it() {
    use edgeflux::render::scene::build;
    let file = fixture("comparison/spot_dielectric.glb");
    for (k, tint, want_warning) in [
        (0.3, [1.0, 1.0, 1.0], false),
        (1.9, [1.0, 1.0, 1.0], false),
        (1.0, [1.0, 0.5, 0.5], true),
        (0.0, [1.0, 1.0, 1.0], false),
    ] {
        let mut loaded = edgeflux::load(&file, &ReadOptions::default()).unwrap();
        let material = &mut loaded.document.json["materials"][0];
        let ior = material["extensions"]["KHR_materials_ior"]["ior"]
            .as_f64()
            .unwrap_or(1.5);
        material["extensions"]["KHR_materials_specular"] =
            serde_json::json!({ "specularFactor": k, "specularColorFactor": tint });
        let scene = build(&loaded, None, &CameraChoice::First, 64, 48).unwrap();
        let f0 = ((ior - 1.0) / (ior + 1.0)).powi(2) * k;
        let want = (1.0 + f0.sqrt()) / (1.0 - f0.sqrt());
        let got = scene.materials[0].ior;
        assert!(
            (got - want).abs() < 1e-12,
            "k = {k}: IOR {got}, want {want}"
        );
        let warned = scene
            .warnings
            .iter()
            .any(|w| w.contains("KHR_materials_specular"));
        assert_eq!(warned, want_warning, "{:?}", scene.warnings);
    }
}

/// The total flux ratio − 1 and the per-pixel relative RMSE of `ours`
/// against `truth` over the pixels `keep` holds (the RMSE over those where
/// either is above 1e-3 of the truth's peak), and that pixel count.
fn flux_and_rmse(ours: &[f64], truth: &[f64], keep: &[bool]) -> (f64, f64, usize) {
    let peak = truth.iter().cloned().fold(0.0, f64::max);
    let (mut so, mut st, mut se, mut n) = (0.0, 0.0, 0.0, 0usize);
    for i in (0..truth.len()).filter(|&i| keep[i]) {
        so += ours[i];
        st += truth[i];
        if truth[i] > 1e-3 * peak || ours[i] > 1e-3 * peak {
            se += (ours[i] - truth[i]).powi(2);
            n += 1;
        }
    }
    (so / st - 1.0, (se / n as f64).sqrt() / (st / n as f64), n)
}

/// The edge layer's grey (R + G + B) radiance per pixel.
fn grey_edges(frame: &edgeflux::render::Frame) -> Vec<f64> {
    frame
        .edge
        .radiance
        .iter()
        .map(|p| (p[0] + p[1] + p[2]) as f64)
        .collect()
}

/// A part (`spec`, at roughness 0.35) with fillets `r_px` pixels in radius
/// in a frame of `height` rows (the world size of a pixel at the part, for
/// the camera write_scene places: distance = R / sin(fov/2) × 1.05, R the
/// bounding radius), written into `dir` and annotated at `angle_deg`.
fn annotated_prism(
    dir: &std::path::Path,
    spec: edgeflux::parts::SceneSpec,
    r_px: f64,
    height: usize,
    angle_deg: f64,
) -> PathBuf {
    let mut spec = spec;
    spec.roughness = 0.35;
    let (lo, hi) = edgeflux::weld::bounds(&spec.mesh.positions).unwrap();
    let distance = (hi - lo).length() as f64 / 2.0 / (spec.yfov as f64 / 2.0).sin() * 1.05;
    let pixel = 2.0 * distance * (spec.yfov as f64 / 2.0).tan() / height as f64;
    spec.node_extras = Some(serde_json::json!({ "edgeflux_radius": r_px * pixel }));
    let options = edgeflux::AnnotateOptions {
        angle_deg,
        ..Default::default()
    };
    write_annotated(dir, "prism", &spec, &options)
}

/// `spec` written into `dir` as NAME.glb and annotated with `options` into
/// NAME.annotated.glb, whose path is returned.
fn write_annotated(
    dir: &std::path::Path,
    name: &str,
    spec: &edgeflux::parts::SceneSpec,
    options: &edgeflux::AnnotateOptions,
) -> PathBuf {
    let raw = dir.join(format!("{name}.glb"));
    edgeflux::parts::write_scene(spec, &raw).unwrap();
    let annotated = dir.join(format!("{name}.annotated.glb"));
    edgeflux::annotate_file(
        &raw,
        &annotated,
        &ReadOptions::default(),
        options,
        &Default::default(),
    )
    .unwrap();
    annotated
}

/// Render an annotated file at w × h, and its brute-force edge layer with
/// `along` × `across` elements per pixel: with the corner patches and every
/// pixel, or without them and the pixels away from corners.
fn render_with_brute_force(
    file: &std::path::Path,
    w: usize,
    h: usize,
    along: f64,
    across: f64,
    corners: bool,
) -> (edgeflux::render::Frame, Vec<f64>, Vec<bool>) {
    use edgeflux::shade::principled::Model;
    let (frame, scene) = render_and_scene(file, w, h);
    use edgeflux::edge_pass::brute;
    let (truth, keep) = if corners {
        (
            brute::specular_image_with_corners(&scene, Model::Principled, along, across),
            vec![true; w * h],
        )
    } else {
        (
            brute::specular_image(&scene, Model::Principled, along, across),
            brute::away_from_corners(&scene),
        )
    };
    (frame, truth, keep)
}

/// The edge layer against a brute-force integral over the fillet surfaces
/// ([`edgeflux::edge_pass::brute`]: every element shaded at its own
/// position and splatted by its projected area), on convex boxes where
/// every fillet point facing the viewer is visible and unshadowed. Pixels
/// near projected corners are left out (the pass trims fillets there, the
/// brute force does not). Tolerances: total flux 0.1% and per-pixel
/// relative RMSE 1%; measured 2e-5 and 0.22–0.49%. Then again with the
/// corner patches on every pixel, the brute force cutting the fillets back
/// as the edge pass does and sampling each patch's sphere
/// ([`edgeflux::edge_pass::brute::specular_image_with_corners`]): measured
/// 3e-5 and 0.55% (cube), 2e-5 and 0.47% (sub-pixel box); the cube's rest
/// is its brightest corner glints, about 1% off in a few pixels, where the
/// pieces' flux is spread evenly over each piece's projection (0.52% and
/// 0.46% with the finer pieces that the cubature's cruder error indicator
/// used to leave, before 2026-12-22). The brute
/// force's own discretisation of the fillets (40 elements per pixel along
/// the edge, each spread by exact length, and 100 per pixel across)
/// changes neither figure when refined.
#[test]
fn edge_layer_matches_a_brute_force_surface_integral() {
    for corners in [false, true] {
        for (name, w, h) in [("cube_four_lights", 320, 240), ("box_subpixel", 160, 120)] {
            let file = fixture(&format!("comparison/{name}.glb"));
            let (frame, truth, keep) = render_with_brute_force(&file, w, h, 40.0, 100.0, corners);
            let (flux, rmse, n) = flux_and_rmse(&grey_edges(&frame), &truth, &keep);
            let what = if corners {
                "with corners"
            } else {
                "away from corners"
            };
            eprintln!("{name} {what}: flux {flux:+.5}, relative RMSE {rmse:.4} over {n} pixels");
            assert!(flux.abs() < 0.001, "{name} {what}: flux {flux}");
            assert!(rmse < 0.01, "{name} {what}: relative RMSE {rmse}");
        }
    }
}

/// A tessellated round edge is a run of short straight fillets turning by
/// a few degrees at each vertex; they meet on the mitre planes that bisect
/// the turns (`edge_pass::splat::mitres_at`), as the Bevel modifier's do.
/// 24- and 16-sided prisms' two rims (15° and 22.5° turns; their side
/// seams, at 15° and 22.5°, are no features) against the brute-force
/// integral over the same mitred fillets (each element kept on its side of
/// the planes), on every pixel: fillets of 1 and 4 px, with the tolerances
/// of `edge_layer_matches_a_brute_force_surface_integral` (flux 0.1%, RMSE
/// 1%). Cut square at each vertex instead, the 4 px rims left wedges
/// uncovered on the outer side of each turn and covered them twice on the
/// inner side. Every rim end is mitred and none is cut back: the brute
/// force follows the pass's joints, so this is checked on its own (at
/// 22.5°, beyond the straight-line tolerance, the rims were cut back by
/// about 5 r at every vertex, and a 16-sided cylinder's rims came out
/// dashed against Cycles).
#[test]
fn mitred_rims_match_a_brute_force_surface_integral() {
    use edgeflux::edge_pass::splat;
    use edgeflux::parts::{circle, extrude, SceneSpec};
    use edgeflux::render::scene::build;
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (320usize, 240usize);
    for sides in [24usize, 16] {
        for r_px in [1.0f64, 4.0] {
            let mut spec = SceneSpec::new(
                "prism",
                extrude(&circle(glam::Vec2::ZERO, 0.5, sides), &[], 0.4, 0.0),
            );
            spec.view_direction = glam::Vec3::new(0.6, 0.5, 1.0);
            let annotated = annotated_prism(dir.path(), spec, r_px, h, 30.0);
            let loaded = edgeflux::load(&annotated, &ReadOptions::default()).unwrap();
            let stored = edgeflux::stored::read_stored(&loaded.document)
                .unwrap()
                .expect("an annotated file");
            let scene = build(&loaded, Some(&stored), &CameraChoice::First, w, h).unwrap();
            let ends = splat::trims_and_corners(&scene.edges, scene.extent);
            assert!(
                ends.trims.iter().flatten().all(|&t| t == 0.0),
                "{sides} sides: no end cut back"
            );
            assert!(
                ends.mitres.iter().flatten().all(Option::is_some),
                "{sides} sides: every end mitred"
            );
            let (frame, truth, _) = render_with_brute_force(&annotated, w, h, 40.0, 100.0, true);
            assert_eq!(
                frame.summary.edges,
                2 * sides,
                "the two rims' edges, no seams"
            );
            let (flux, rmse, n) = flux_and_rmse(&grey_edges(&frame), &truth, &vec![true; w * h]);
            eprintln!("{sides} sides, {r_px} px rims: flux {flux:+.5}, relative RMSE {rmse:.4} over {n} pixels");
            assert!(flux.abs() < 0.001, "{sides} sides, {r_px} px: flux {flux}");
            assert!(
                rmse < 0.01,
                "{sides} sides, {r_px} px: relative RMSE {rmse}"
            );
        }
    }
}

/// Radius and turning-angle sweep of the edge pass against the brute-force
/// integral over exact circular fillets (as
/// `edge_layer_matches_a_brute_force_surface_integral`): prisms whose side
/// edges turn by 30°, 60°, 90°, 120° and 150°, with fillets of 0.2, 1, 3
/// and 8 px, under the paper's four lights. The prism's cap edges turn by
/// 90°. Tolerances: total flux 0.5% and per-pixel relative RMSE 2% (3×3
/// blurred for fillets under a pixel). Cycles' Bevel makes exact arcs only
/// at 90°, so for the other angles this is the exact-arc reference we have.
#[test]
fn radius_and_angle_sweep_against_brute_force() {
    use edgeflux::parts::SceneSpec;
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (320usize, 240usize);
    let mut table = String::new();
    let mut failures = Vec::new();
    for turn in [30.0f32, 60.0, 90.0, 120.0, 150.0] {
        for r_px in [0.2f64, 1.0, 3.0, 8.0] {
            let mut spec = SceneSpec::new("prism", edgeflux::parts::turning_prism(turn, 0.8));
            spec.view_direction = glam::Vec3::new(0.7, 0.5, 1.2);
            let annotated = annotated_prism(dir.path(), spec, r_px, h, 20.0);
            let (frame, truth, keep) = render_with_brute_force(&annotated, w, h, 20.0, 60.0, false);
            let grey = |i: usize| {
                let p = frame.edge.radiance[i];
                (p[0] + p[1] + p[2]) as f64
            };
            let blur = |img: &dyn Fn(usize) -> f64, i: usize| {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                let mut s = 0.0;
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (xx, yy) = (
                            (x + dx).clamp(0, w as i64 - 1),
                            (y + dy).clamp(0, h as i64 - 1),
                        );
                        s += img(yy as usize * w + xx as usize);
                    }
                }
                s / 9.0
            };
            let truth_at = |i: usize| truth[i];
            let subpixel = r_px < 1.0;
            let (mut so, mut st, mut se, mut n) = (0.0, 0.0, 0.0, 0usize);
            let peak = truth.iter().cloned().fold(0.0f64, f64::max);
            for i in 0..w * h {
                if !keep[i] {
                    continue;
                }
                so += grey(i);
                st += truth[i];
                let (o, t) = if subpixel {
                    (blur(&grey, i), blur(&truth_at, i))
                } else {
                    (grey(i), truth[i])
                };
                if truth[i] > 1e-3 * peak || grey(i) > 1e-3 * peak {
                    se += (o - t).powi(2);
                    n += 1;
                }
            }
            if st <= 0.0 || n == 0 {
                table.push_str(&format!(
                    "  turn {turn:5.1}° r {r_px:3.1} px: no edge flux in view\n"
                ));
                continue;
            }
            let mean = st / n as f64;
            let flux = so / st - 1.0;
            let rmse = (se / n as f64).sqrt() / mean;
            table.push_str(&format!(
                "  turn {turn:5.1}° r {r_px:3.1} px: flux {flux:+.5} rmse{} {rmse:.4} over {n} px\n",
                if subpixel { " (3×3)" } else { "" }
            ));
            if flux.abs() > 0.005 || rmse > 0.02 {
                failures.push(format!(
                    "turn {turn}° r {r_px} px: flux {flux:+.5} rmse {rmse:.4}"
                ));
            }
        }
    }
    eprintln!("\nedge layer against the brute-force integral:\n{table}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Corner patches: every corner of the bevelled cube is a sphere patch
/// whose centre lies r inside each of its three faces, and whose fillets
/// end r from the vertex, where the other fillets' strips begin (as
/// splat::trims cuts them at right angles); the hex prism's corners are
/// patches too, with their fillets cut back to the feet of the ball's
/// centre. The L-bracket's two vertices on its concave edge, where the
/// end face's outline turns inwards, are saddle patches (the rolling
/// ball's torus round the cove): each joins its three fillets' end cross
/// sections exactly, in position and normal, and meets the end face in
/// its plane with the face's normal.
#[test]
fn corners_are_rolling_ball_patches() {
    use edgeflux::edge_pass::{corner::find_corners, splat};
    for (name, count, right_angled) in [
        ("cube_four_lights", 8, true),
        // Twelve vertices but the two at the ends of its concave edge.
        ("l_bracket_sun", 12, true),
        ("hex_prism", 12, false),
    ] {
        let scene = small_scene(&fixture(&format!("comparison/{name}.glb")));
        let ends = splat::ends_by_vertex(&scene.edges, scene.extent);
        let corners = find_corners(&scene.edges, &ends);
        let trims = splat::trims(&scene.edges, scene.extent);
        let tol = 1e-9 * scene.extent;
        let mut saddles = 0;
        for c in &corners {
            if let Some(s) = &c.saddle {
                saddles += 1;
                // The fillets' frames and the patch's come from the faces'
                // float32 normals (the bracket's side face normal leans
                // 4e-8 towards its end face's): they agree to about 1e-7.
                saddle_joins_its_fillets(name, &scene.edges, c, s, 1e-6);
                continue;
            }
            for n in c.normals {
                let depth = (c.vertex - c.centre).dot(n);
                assert!((depth - c.radius).abs() < tol, "{name}: {depth}");
            }
            for &(i, end, foot) in &c.trims {
                let e = &scene.edges[i];
                assert!(!e.concave, "{name}: a patch beside a concave edge");
                // The foot of the centre on the edge's line, and the centre
                // r from that line (on the fillet's axis).
                let p = if end == 0 { e.p0 } else { e.p1 };
                let d = ((if end == 0 { e.p1 } else { e.p0 }) - p).normalize();
                let off = c.centre - p;
                assert!((off.dot(d) - foot).abs() < tol, "{name}");
                if right_angled {
                    assert!((foot - c.radius).abs() < tol, "{name}: {foot}");
                    assert!((foot - trims[i][end]).abs() < tol, "{name}");
                }
            }
        }
        assert_eq!(corners.len(), count, "{name}");
        let expected_saddles = if name == "l_bracket_sun" { 2 } else { 0 };
        assert_eq!(saddles, expected_saddles, "{name}: saddle patches");
        eprintln!(
            "{name}: {} corner patches, {saddles} saddles",
            corners.len()
        );
    }
}

/// The scene of an annotated file, at 64 × 48 from its first camera: what
/// the corner tests read (its edges and corners, not its pixels).
fn small_scene(file: &std::path::Path) -> edgeflux::render::scene::Scene {
    scene_at(file, 64, 48)
}

/// An annotated file's scene for a w × h frame through its first camera.
fn scene_at(file: &std::path::Path, w: usize, h: usize) -> edgeflux::render::scene::Scene {
    let loaded = edgeflux::load(file, &ReadOptions::default()).unwrap();
    let stored = edgeflux::stored::read_stored(&loaded.document)
        .unwrap()
        .expect("an annotated file");
    edgeflux::render::scene::build(&loaded, Some(&stored), &CameraChoice::First, w, h).unwrap()
}

/// An annotated file rendered at w × h (quietly, default settings), and
/// its scene for that frame.
fn render_and_scene(
    file: &std::path::Path,
    w: usize,
    h: usize,
) -> (edgeflux::render::Frame, edgeflux::render::scene::Scene) {
    let loaded = edgeflux::load(file, &ReadOptions::default()).unwrap();
    let options = RenderOptions {
        width: w,
        height: h,
        quiet: true,
        ..Default::default()
    };
    let frame = render(&loaded, &options).unwrap();
    (frame, scene_at(file, w, h))
}

/// Every kind of corner where three 90° fillets meet, on a plate with a
/// boss and a pocket (`parts::plate_with_boss_and_pocket`): the plate's
/// and the boss's outer corners (three convex fillets) and the pocket's
/// floor (three coves) are sphere patches, their centres r inside each
/// face (outside, for the coves) and on each fillet's axis where it ends;
/// the pocket's rim (two convex fillets and a cove) and the boss's foot
/// (two coves and a convex fillet) are saddles that join their fillets
/// (`saddle_joins_its_fillets`). A vertex left without a patch would show
/// as a missing count.
#[test]
fn every_three_fillet_corner_kind_gets_its_patch() {
    use edgeflux::edge_pass::{corner::find_corners, splat};
    let dir = tempfile::tempdir().unwrap();
    let spec = edgeflux::parts::boss_and_pocket_scene();
    let options = edgeflux::AnnotateOptions {
        radius: edgeflux::RadiusSpec::Absolute(0.01),
        ..Default::default()
    };
    let annotated = write_annotated(dir.path(), "boss_and_pocket", &spec, &options);
    let scene = small_scene(&annotated);
    let ends = splat::ends_by_vertex(&scene.edges, scene.extent);
    let corners = find_corners(&scene.edges, &ends);
    let tol = 1e-6;
    let (mut convex, mut concave, mut inside, mut outside) = (0, 0, 0, 0);
    for c in &corners {
        if let Some(s) = &c.saddle {
            saddle_joins_its_fillets("boss_and_pocket", &scene.edges, c, s, tol);
            if s.sign < 0.0 {
                inside += 1;
            } else {
                outside += 1;
            }
            continue;
        }
        let s = if c.concave { -1.0 } else { 1.0 };
        for n in c.normals {
            let depth = (c.vertex - c.centre).dot(n);
            assert!(
                (depth - s * c.radius).abs() < tol * c.radius,
                "depth {depth}"
            );
        }
        for &(i, end, foot) in &c.trims {
            let e = &scene.edges[i];
            assert_eq!(e.concave, c.concave, "a sphere patch joins one kind");
            // The fillet's axis at its end, Q ∓ b r / cos(θ/2), is the
            // ball's centre.
            let (p, other) = if end == 0 { (e.p0, e.p1) } else { (e.p1, e.p0) };
            let q = p + (other - p).normalize() * foot;
            let half = 0.5 * (e.phi[1] - e.phi[0]);
            let b = (e.phi[0] + half).cos() * e.u + (e.phi[0] + half).sin() * e.w;
            let axis = q - s * b * (e.radius / half.cos());
            assert!(
                (axis - c.centre).length() < tol * c.radius,
                "axis {axis} centre {}",
                c.centre
            );
        }
        if c.concave {
            concave += 1;
        } else {
            convex += 1;
        }
    }
    assert_eq!(
        (convex, concave, inside, outside),
        (12, 4, 4, 4),
        "sphere patches (convex, concave), saddles (ball inside, outside)"
    );
}

/// A saddle patch against the fillets it joins: at each fillet's end
/// (its trim from the vertex) the fillet's cross section, X = Q ∓ b r /
/// cos(θ/2) ± r N(φ) (Q on the sharp edge, b the bisector; the upper
/// signs for a convex fillet), has at every φ the patch's point of the
/// same normal: the convex ones at ψ = 0 or θ, the cove at t = 0. At
/// t = π/2 the patch lies in the end face's plane with its normal. Within
/// `tol` in the normals and `tol` r in position.
fn saddle_joins_its_fillets(
    name: &str,
    edges: &[edgeflux::render::scene::WorldEdge],
    c: &edgeflux::edge_pass::corner::Corner,
    s: &edgeflux::edge_pass::corner::Saddle,
    tol_normal: f64,
) {
    let tol = tol_normal * c.radius;
    for (j, &(i, end, foot)) in c.trims.iter().enumerate() {
        let e = &edges[i];
        // The third fillet (square to F) meets the patch at t = 0, the two
        // along F at ψ = 0 and θ.
        let third = j == 2;
        let (p, other) = if end == 0 { (e.p0, e.p1) } else { (e.p1, e.p0) };
        let q = p + (other - p).normalize() * foot;
        let half = 0.5 * (e.phi[1] - e.phi[0]);
        let normal = |phi: f64| phi.cos() * e.u + phi.sin() * e.w;
        let bis = normal(e.phi[0] + half);
        let sign = if e.concave { -1.0 } else { 1.0 };
        for k in 0..=8 {
            let n = normal(e.phi[0] + 2.0 * half * k as f64 / 8.0);
            let x = q - sign * bis * (e.radius / half.cos()) + sign * e.radius * n;
            let (psi, t) = if third {
                (n.dot(s.across).atan2(n.dot(s.start)), 0.0)
            } else {
                // ψ = 0 at the fillet beside the first side face.
                let beside_start = [normal(e.phi[0]), normal(e.phi[1])]
                    .iter()
                    .any(|f| f.dot(s.start) > 1.0 - 1e-9);
                let psi = if beside_start { 0.0 } else { s.sweep };
                (psi, n.dot(s.up).clamp(-1.0, 1.0).asin())
            };
            let (px, pn) = (s.point(psi, t), s.normal(psi, t));
            assert!(
                (px - x).length() < tol && (pn - n).length() < tol_normal,
                "{name}: edge {i} at φ step {k}: patch {px} {pn}, fillet {x} {n}"
            );
        }
        if third {
            assert!((foot - c.radius).abs() < tol, "{name}: third trim {foot}");
        }
    }
    // The faces' parts the patch replaces: F's in its plane, the side
    // faces' reaching from the vertex along the third edge, r, within the
    // side face.
    let (third, _, _) = c.trims[2];
    let e3 = &edges[third];
    let far = if (e3.p0 - c.vertex).length() < (e3.p1 - c.vertex).length() {
        e3.p1
    } else {
        e3.p0
    };
    let third_dir = (far - c.vertex).normalize();
    for &(f, quad) in &c.face_corners {
        for q in quad {
            let off = q - c.vertex;
            assert!(
                c.normals[f].dot(off).abs() < tol,
                "{name}: cut off its face {f}"
            );
            if f != 0 {
                let along = off.dot(third_dir);
                assert!(
                    along > -tol && along < c.radius + tol,
                    "{name}: side face cut {along} along the third edge"
                );
            }
        }
    }
    for k in 0..=8 {
        let psi = s.sweep * k as f64 / 8.0;
        let x = s.point(psi, std::f64::consts::FRAC_PI_2);
        assert!(
            s.up.dot(x - c.vertex).abs() < tol,
            "{name}: off the end face"
        );
        assert!((s.normal(psi, std::f64::consts::FRAC_PI_2) - s.up).length() < tol_normal);
    }
}

/// One edge of an annotated part (`spec`, fillets of radius 0.01), the
/// one whose both ends `on_edge` accepts, rendered at 320 × 240 and
/// integrated by brute force with a shadow ray per element and light
/// ([`edgeflux::edge_pass::brute::specular_image_shadowed`], through the
/// same bevelled solid as the pass's rays), compared on that edge's
/// pixels away from its corners: (flux error, relative RMSE, pixels,
/// pixels lit, pixels in shadow).
fn shadowed_edge_against_brute_force(
    spec: &edgeflux::parts::SceneSpec,
    on_edge: impl Fn(glam::DVec3) -> bool,
) -> (f64, f64, usize, usize, usize) {
    use edgeflux::edge_pass::{brute, cutaway::CutAway};
    use edgeflux::render::bvh::Bvh;
    use edgeflux::shade::principled::Model;
    let dir = tempfile::tempdir().unwrap();
    let options = edgeflux::AnnotateOptions {
        radius: edgeflux::RadiusSpec::Absolute(0.01),
        ..Default::default()
    };
    let annotated = write_annotated(dir.path(), &spec.name, spec, &options);
    let (w, h) = (320usize, 240usize);
    let (frame, scene) = render_and_scene(&annotated, w, h);
    let edge = scene
        .edges
        .iter()
        .find(|e| on_edge(e.p0) && on_edge(e.p1))
        .expect("the edge compared")
        .clone();
    // Shadows from every triangle and every fillet's cut-away; the one
    // edge integrated.
    let bvh = Bvh::build(&scene.positions, &scene.triangles);
    let occluders = CutAway::new(&scene, &bvh);
    let mut alone = scene_at(&annotated, w, h);
    alone.edges = vec![edge.clone()];
    let truth = brute::specular_image_shadowed(&alone, Model::Principled, 40.0, 400.0, &occluders);
    // (The trims come from every edge at the vertices, so the mask from
    // the whole scene.)
    let away = brute::away_from_corners(&scene);
    let keep: Vec<bool> = (0..w * h)
        .map(|i| away[i] && frame.edge.edge_id[i] == edge.id)
        .collect();
    let peak = truth.iter().cloned().fold(0.0, f64::max);
    let lit = (0..w * h)
        .filter(|&i| keep[i] && truth[i] > 0.05 * peak)
        .count();
    let dark = (0..w * h)
        .filter(|&i| keep[i] && truth[i] < 1e-3 * peak)
        .count();
    let (flux, rmse, n) = flux_and_rmse(&grey_edges(&frame), &truth, &keep);
    (flux, rmse, n, lit, dark)
}

/// Shadow boundaries across and along a fillet, against the brute-force
/// surface integral that shadows each element
/// (`shadowed_edge_against_brute_force`), with the tolerances of the
/// unshadowed check (`edge_layer_matches_a_brute_force_surface_integral`:
/// flux 0.1%, RMSE 1%), but for the cove's flux (below).
/// - A post stands behind a long low block. A sun from behind and to the
///   left throws the post's shadow over the block's front top edge, its
///   sides oblique to the edge: the lit length ends between the pass's
///   light nodes (8 px apart), where linear interpolation spread the step
///   over their distance. Measured: flux +0.003%, RMSE 0.45% over 255
///   pixels; with the nodes only, no nodes added about the boundaries,
///   RMSE 2.4%.
/// - The plate with a boss and a pocket, lit only by its low front light
///   (the boss-and-pocket scene's light 2). The pocket's front rim
///   shadows the floor cove at the back wall's foot, the boundary across
///   the cove's section between the lobe's peak (in shadow) and the wall
///   (lit). With one shadow ray per section, at the peak, that cove was
///   dark. Measured: flux +0.23%, RMSE 0.36% over its 34 pixels. Its
///   brightest pixel, a few pixels from the edge's end, was 16% dark (RMSE
///   5.7%): the light nodes agreed on which lights reach the section (its
///   peak in shadow, its wall side lit), so no node was added between
///   them, and the steps interpolated across a shadow boundary that moved
///   across the cove. Nodes are now added where the lit part moves
///   (`LitRanges::moved_from`). Held to RMSE 1%, and to flux 0.5%: the
///   brute force's own flux here converges only as 1/N in the elements
///   across the fillet, since the shadow boundary cuts each row of them
///   and a row's lit share is resolved to one element (ours against it
///   at 400, 800 and 1600 elements per pixel across: +0.23%, +0.04%,
///   −0.06%, RMSE 0.36%, 0.18%, 0.18%; extrapolated, about −0.16%).
///
/// The brute force takes 400 elements per pixel of the fillet's width
/// across (at 100 the pocket's cove, its shadow boundary near the lobe's
/// peak, came out 1% low).
#[test]
fn shadow_boundaries_on_a_fillet_match_a_brute_force_integral() {
    use edgeflux::parts::{box_part, Light, SceneSpec};
    use glam::Vec3;
    let mut mesh = box_part(Vec3::new(1.0, 0.3, 0.1));
    mesh.append(
        &box_part(Vec3::new(0.15, 0.15, 0.7)),
        Vec3::new(0.45, 0.45, 0.0),
    );
    let mut post = SceneSpec::new("post_and_block", mesh);
    post.view_direction = Vec3::new(0.2, -1.0, 0.8);
    post.roughness = 0.35;
    post.lights = vec![Light::Directional {
        direction: Vec3::new(0.35, -0.6, -0.72),
        lux: 683.0,
    }];
    // The block's front top edge: y = 0, z = 0.1.
    let front_top = |p: glam::DVec3| p.y.abs() < 1e-6 && (p.z - 0.1).abs() < 1e-6;
    let mut pocket = edgeflux::parts::boss_and_pocket_scene();
    pocket.lights = vec![Light::Point {
        position: Vec3::new(1.0539, -1.3688, 0.6822),
        candela: 1000.0,
    }];
    // The pocket floor's back cove: y = 0.4, z = 0.04.
    let back_cove = |p: glam::DVec3| (p.y - 0.4).abs() < 1e-6 && (p.z - 0.04).abs() < 1e-6;
    // (part, which edge, its flux tolerance)
    type Case<'a> = (&'a SceneSpec, &'a dyn Fn(glam::DVec3) -> bool, f64);
    let cases: [Case; 2] = [(&post, &front_top, 0.001), (&pocket, &back_cove, 0.005)];
    for (spec, on_edge, flux_tolerance) in cases {
        let (flux, rmse, n, lit, dark) = shadowed_edge_against_brute_force(spec, on_edge);
        let name = &spec.name;
        eprintln!("{name}: flux {flux:+.5}, relative RMSE {rmse:.4} over {n} pixels ({lit} lit, {dark} in shadow)");
        assert!(lit > 20, "{name}: {lit} lit pixels");
        assert!(flux.abs() < flux_tolerance, "{name}: flux {flux}");
        assert!(rmse < 0.01, "{name}: relative RMSE {rmse}");
    }
}
