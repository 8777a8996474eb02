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

/// The plate with a boss and a pocket ([`plate_with_boss_and_pocket`]:
/// every kind of corner where three fillets meet), seen from above and in
/// front, for checking corner patches and shadows (`examples/boss_and_pocket`
/// and the render tests).
pub fn boss_and_pocket_scene() -> SceneSpec {
    let part = plate_with_boss_and_pocket(
        Vec2::new(1.0, 0.6),
        0.12,
        0.2,
        0.08,
        Vec2::new(0.3, 0.3),
        Vec2::new(0.7, 0.3),
    );
    let mut spec = SceneSpec::new("boss_and_pocket", part);
    spec.view_direction = Vec3::new(0.3, -0.6, 1.0);
    spec.base_color = [0.9, 0.64, 0.35, 1.0];
    spec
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

/// The Cycles comparison scenes kept in `fixtures/comparison/`: (name,
/// scene). Each sets its fillet radius through node extras
/// (`edgeflux_radius`), so that annotating with the defaults reproduces it
/// (at 20° for the angle sweep, whose 30° edges lie on the default
/// threshold). Between them they cover point, spot and directional lights,
/// metal and dielectric, cast shadows, convex and concave, edges turning
/// by 30° to 150°, and fillet radii from 0.2 px to 8 px at the resolutions
/// in `fixtures/comparison/scenes.json`.
pub fn comparison_scenes() -> Vec<(&'static str, SceneSpec)> {
    let radius = |r: f32| Some(serde_json::json!({ "edgeflux_radius": r }));
    // The paper's figure: a cube under four point lights.
    let mut cube = SceneSpec::new("cube_four_lights", box_part(Vec3::ONE));
    cube.base_color = [0.9, 0.9, 0.9, 1.0];
    cube.roughness = 0.35;
    cube.view_direction = Vec3::new(1.0, 0.8, 1.3);
    cube.node_extras = radius(0.03);
    let mut eight = cube.clone();
    eight.name = "cube_eight_px".into();
    eight.node_extras = radius(0.065);
    // Metal box whose fillets are about half a pixel wide at 160×120. Its
    // roughness is 0.3: at 0.15 the highlights shrink to sub-pixel glints
    // whose Cycles noise stayed at 4% of the total flux (full layer) even at
    // 8192 samples, too much for a reference.
    let mut subpixel = SceneSpec::new("box_subpixel", box_part(Vec3::new(1.0, 0.8, 0.6)));
    subpixel.roughness = 0.3;
    subpixel.node_extras = radius(0.007);
    // The radius sweep's two ends, as the issue names them: the same box
    // with fillets of 0.2 px at 160×120, and the cube with fillets of 8 px
    // at 320×240 (both as the cube and the box above, but for the radius).
    let mut fifth = subpixel.clone();
    fifth.name = "box_fifth_px".into();
    fifth.node_extras = radius(0.0028);
    // L-bracket: a concave edge, a sun casting the upright's shadow on the
    // foot, and a point light; blue dielectric.
    let mut bracket = SceneSpec::new("l_bracket_sun", l_bracket(1.2, 1.0, 0.25, 0.8));
    bracket.base_color = [0.1, 0.25, 0.6, 1.0];
    bracket.metallic = 0.0;
    bracket.roughness = 0.3;
    bracket.view_direction = Vec3::new(1.2, 0.9, 1.0);
    bracket.lights = vec![
        Light::Directional {
            direction: Vec3::new(0.5, -0.8, -0.35),
            lux: 683.0 * 3.0,
        },
        Light::Point {
            position: Vec3::new(2.5, 2.0, 3.0),
            candela: 683.0 * 10.0,
        },
    ];
    bracket.node_extras = radius(0.02);
    // Hexagonal prism: 60° side edges with fillets several pixels wide.
    let mut hex = SceneSpec::new("hex_prism", hex_prism(1.0, 0.6));
    hex.base_color = [0.95, 0.75, 0.45, 1.0];
    hex.roughness = 0.3;
    hex.view_direction = Vec3::new(0.9, 1.2, 1.0);
    hex.node_extras = radius(0.05);
    // Red plastic stepped shaft under a spot light.
    let mut shaft = SceneSpec::new(
        "spot_dielectric",
        stepped_shaft(&[(0.3, 0.5), (0.22, 0.8), (0.15, 0.6)], 64),
    );
    shaft.base_color = [0.6, 0.05, 0.04, 1.0];
    shaft.metallic = 0.0;
    shaft.roughness = 0.25;
    shaft.view_direction = Vec3::new(1.0, 0.7, 1.2);
    shaft.lights = vec![Light::Spot {
        position: Vec3::new(1.2, 2.6, 1.8),
        target: Vec3::new(0.0, 0.0, 0.9),
        candela: 683.0 * 40.0,
        inner: 0.35,
        outer: 0.55,
    }];
    shaft.node_extras = radius(0.015);
    // The turning-angle sweep: four upright prisms in a row whose side
    // edges turn by 30°, 60°, 120° and 150° (the last a triangle, its base
    // corners 105°), their rims 90°, r ≈ 2.4 px at 320×240 (the mask
    // round each corner grows with the tangent offset r·tan(θ/2), 8.8 px
    // at 150°, so a wider fillet would leave little of its edge unmasked;
    // each edge is about 110 px long). Each prism
    // is turned about its axis so that one swept edge faces the camera.
    // Annotated at 20° (`comparison_annotate_options`), since its 30°
    // edges lie on the default threshold.
    let view = Vec3::new(0.35, 0.35, 1.0);
    let bearing = view.z.atan2(view.x); // the camera's, in the ground plane
    let upright = glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let mut sweep = PartMesh::default();
    for (k, turn) in [30.0f32, 60.0, 120.0, 150.0].into_iter().enumerate() {
        // turning_prism puts a swept vertex at bearing 0 (the regular
        // polygons) or 90° (the triangle's apex); upright maps the
        // profile's (x, y) to (x, −z), so bearing b faces direction
        // (cos b, 0, −sin b), which must be the view's (x, z) part.
        let vertex_bearing = if turn < 130.0 {
            0.0
        } else {
            90f32.to_radians()
        };
        let spin = glam::Quat::from_rotation_z(-bearing - vertex_bearing);
        let prism = turning_prism(turn, 3.0).rotated(upright * spin);
        sweep.append(&prism, Vec3::new(1.25 * k as f32, 0.0, 0.0));
    }
    let mut angles = SceneSpec::new("angle_sweep", sweep);
    angles.base_color = [0.85, 0.85, 0.9, 1.0];
    angles.roughness = 0.3;
    angles.view_direction = view;
    angles.node_extras = radius(0.06);
    // A plastic cube with textures: an 8×8 checker of orange and teal as
    // its base colour, repeating 1.5 times across each face (texels of
    // about 11 px at 320×240, blended bilinearly over a texel's width at
    // each boundary, where the order of interpolation and sRGB decoding
    // shows), and a metallic-roughness texture of roughness 0.4, metallic
    // 0 (times factors 1 and 0). A dielectric's specular lobe does not
    // depend on its base colour, so the edge layer holds the fillets to
    // the textured roughness while the face layer checks the colour.
    let mut textured = SceneSpec::new("textured_plastic", box_part(Vec3::ONE));
    textured.base_color = [1.0; 4];
    textured.metallic = 0.0;
    textured.roughness = 1.0;
    textured.view_direction = Vec3::new(1.0, 0.8, 1.3);
    textured.node_extras = radius(0.03);
    textured.textures = Some(scene::TextureSpec {
        uvs: scene::box_projection_uvs(&textured.mesh, 1.5),
        base_color: Some(scene::png_rgb(8, 8, |x, y| {
            if (x + y) % 2 == 0 {
                [230, 120, 40]
            } else {
                [40, 150, 170]
            }
        })),
        metallic_roughness: Some(scene::png_rgb(2, 2, |_, _| [255, 102, 0])),
    });
    // The cube again, its base colour its vertex colours (each channel
    // running from 0.2 to 0.9 across the cube, a different way each), and
    // a metallic-roughness checker of metal and dielectric texels
    // (roughness 0.35). The metal's base colour is its F0, so the edge
    // layer holds the fillets to the vertex colours and the textured
    // metallic, which the face layer checks too.
    let mut coloured = SceneSpec::new("coloured_metal", box_part(Vec3::ONE));
    coloured.base_color = [1.0; 4];
    coloured.metallic = 1.0;
    coloured.roughness = 1.0;
    coloured.view_direction = Vec3::new(1.0, 0.8, 1.3);
    coloured.node_extras = radius(0.03);
    coloured.colours = Some(
        coloured
            .mesh
            .positions
            .iter()
            .map(|p| [0.2 + 0.7 * p.x, 0.9 - 0.7 * p.y, 0.2 + 0.35 * (p.z + p.y)])
            .collect(),
    );
    coloured.textures = Some(scene::TextureSpec {
        uvs: scene::box_projection_uvs(&coloured.mesh, 1.5),
        base_color: None,
        metallic_roughness: Some(scene::png_rgb(4, 4, |x, y| {
            [0, 89, if (x + y) % 2 == 0 { 255 } else { 0 }]
        })),
    });
    vec![
        ("cube_four_lights", cube),
        ("box_subpixel", subpixel),
        ("box_fifth_px", fifth),
        ("cube_eight_px", eight),
        ("l_bracket_sun", bracket),
        ("hex_prism", hex),
        ("spot_dielectric", shaft),
        ("angle_sweep", angles),
        ("textured_plastic", textured),
        ("coloured_metal", coloured),
    ]
}

/// The annotation settings of comparison scene `name`: the defaults, but
/// for the angle sweep, whose 30° edges lie on the default 30° threshold.
fn comparison_annotate_options(name: &str) -> crate::AnnotateOptions {
    match name {
        "angle_sweep" => crate::AnnotateOptions {
            angle_deg: 20.0,
            ..Default::default()
        },
        _ => crate::AnnotateOptions::default(),
    }
}

/// Write every comparison scene into `dir` as `NAME.glb`, annotated with
/// the default settings (the angle sweep at 20°); returns the paths
/// written.
pub fn write_comparison_scenes(dir: &std::path::Path) -> crate::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| crate::Error::Write {
        file: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    for (name, spec) in comparison_scenes() {
        let path = dir.join(format!("{name}.glb"));
        write_scene(&spec, &path)?;
        crate::annotate_file(
            &path,
            &path,
            &crate::ReadOptions::default(),
            &comparison_annotate_options(name),
            &crate::write::WriteOptions { in_place: true },
        )?;
        written.push(path);
    }
    Ok(written)
}
