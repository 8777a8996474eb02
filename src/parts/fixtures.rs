//! The fixture scenes kept in `fixtures/parts/`, and the demo scene.

use glam::{Vec2, Vec3};

use super::*;

/// The fixture parts as scenes: (file name, scene). Each has a camera and
/// KHR_lights_punctual lights, and both metallic and dielectric materials
/// appear.
pub fn fixture_scenes() -> Vec<(&'static str, SceneSpec)> {
    let mut bracket = SceneSpec::new("l_bracket", l_bracket(1.2, 1.0, 0.25, 0.8));
    bracket.base_color = [0.1, 0.25, 0.6, 1.0];
    bracket.metallic = 0.0;
    bracket.roughness = 0.4;
    bracket.lights = vec![
        Light::Directional {
            direction: Vec3::new(-0.4, -1.0, -0.6),
            lux: 683.0 * 2.0,
        },
        Light::Point {
            position: Vec3::new(2.5, 2.0, 3.0),
            candela: 683.0 * 8.0,
        },
    ];
    let mut plate = SceneSpec::new(
        "plate_with_holes",
        plate_with_holes(
            Vec2::new(2.0, 1.2),
            0.15,
            &[
                (Vec2::new(0.3, 0.3), 0.12),
                (Vec2::new(1.7, 0.3), 0.12),
                (Vec2::new(1.7, 0.9), 0.12),
                (Vec2::new(0.3, 0.9), 0.12),
            ],
            48,
        ),
    );
    plate.node_extras =
        Some(serde_json::json!({ "edgeflux_radius": 0.01, "part_number": "PL-2012" }));
    let mut shaft = SceneSpec::new(
        "stepped_shaft",
        stepped_shaft(&[(0.3, 0.5), (0.22, 0.8), (0.15, 0.6)], 64),
    );
    shaft.roughness = 0.2;
    let mut gear = SceneSpec::new("spur_gear", spur_gear(20, 0.1, 0.3, 0.25, 6));
    gear.base_color = [0.9, 0.64, 0.35, 1.0];
    let mut nut = SceneSpec::new("hex_nut", hex_nut(1.0, 0.3, 0.45, 48));
    nut.lights = vec![Light::Spot {
        position: Vec3::new(1.5, 2.5, 2.0),
        target: Vec3::ZERO,
        candela: 683.0 * 20.0,
        inner: 0.3,
        outer: 0.5,
    }];
    vec![
        (
            "box.gltf",
            SceneSpec::new("box", box_part(Vec3::new(1.0, 0.8, 0.6))),
        ),
        ("l_bracket.glb", bracket),
        ("hex_nut.glb", nut),
        ("plate_with_holes.glb", plate),
        ("stepped_shaft.glb", shaft),
        ("spur_gear.glb", gear),
    ]
}

/// The bundled default scene of `edgeflux demo`: the spur gear.
pub fn demo_scene() -> SceneSpec {
    fixture_scenes()
        .into_iter()
        .find(|(name, _)| name.starts_with("spur_gear"))
        .map(|(_, s)| s)
        .expect("the gear is a fixture")
}

/// Write every fixture scene into `dir`; returns the paths written.
pub fn write_fixtures(dir: &std::path::Path) -> crate::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| crate::Error::Write {
        file: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    for (name, spec) in fixture_scenes() {
        let path = dir.join(name);
        write_scene(&spec, &path)?;
        written.push(path);
    }
    Ok(written)
}
