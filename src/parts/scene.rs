//! Writing a generated part as a complete glTF scene: the mesh, a material,
//! a perspective camera that frames it, and KHR_lights_punctual lights.

use std::path::Path;

use glam::{Mat3, Quat, Vec3};
use serde_json::{json, Value};

use super::PartMesh;
use crate::error::Result;
use crate::write::{glb_bytes, write_atomic};

/// A KHR_lights_punctual light. Intensities are in the extension's units:
/// candela for point and spot lights, lux for directional ones.
#[derive(Clone, Debug)]
pub enum Light {
    Point {
        position: Vec3,
        candela: f32,
    },
    Spot {
        position: Vec3,
        target: Vec3,
        candela: f32,
        inner: f32,
        outer: f32,
    },
    Directional {
        direction: Vec3,
        lux: f32,
    },
}

/// Everything needed to write a part as a scene.
#[derive(Clone, Debug)]
pub struct SceneSpec {
    pub name: String,
    pub mesh: PartMesh,
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    /// Direction from the part's centre towards the camera.
    pub view_direction: Vec3,
    /// Vertical field of view, radians.
    pub yfov: f32,
    /// Lights; empty means the four point lights of the paper's cube figure,
    /// placed around the camera.
    pub lights: Vec<Light>,
    /// Extras for the mesh's node (e.g. `{"edgeflux_radius": 0.01}`).
    pub node_extras: Option<Value>,
    /// Texture coordinates and the material's textures, if any.
    pub textures: Option<TextureSpec>,
    /// Linear vertex colours (COLOR_0, float RGB), one per mesh vertex,
    /// which multiply the base colour.
    pub colours: Option<Vec<[f32; 3]>>,
}

/// The material's textures of a [`SceneSpec`], with the mesh's texture
/// coordinates (TEXCOORD_0). The images are embedded as PNG in the buffer
/// and sampled with glTF's default sampler (linear, repeat).
#[derive(Clone, Debug)]
pub struct TextureSpec {
    /// One per mesh vertex.
    pub uvs: Vec<[f32; 2]>,
    /// PNG bytes of `baseColorTexture` (sRGB).
    pub base_color: Option<Vec<u8>>,
    /// PNG bytes of `metallicRoughnessTexture` (G roughness, B metallic).
    pub metallic_roughness: Option<Vec<u8>>,
}

/// PNG bytes of an RGB image of `width` × `height` (row 0 at the top).
pub fn png_rgb(width: u32, height: u32, pixel: impl Fn(u32, u32) -> [u8; 3]) -> Vec<u8> {
    let img = image::RgbImage::from_fn(width, height, |x, y| image::Rgb(pixel(x, y)));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("an in-memory PNG encodes");
    out.into_inner()
}

/// Texture coordinates by box projection: each vertex takes the two world
/// axes across its normal's dominant one, times `scale`.
pub fn box_projection_uvs(mesh: &PartMesh, scale: f32) -> Vec<[f32; 2]> {
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| {
            let a = n.abs();
            let (u, v) = if a.x >= a.y && a.x >= a.z {
                (p.z, p.y)
            } else if a.y >= a.z {
                (p.x, p.z)
            } else {
                (p.x, p.y)
            };
            [u * scale, v * scale]
        })
        .collect()
}

impl SceneSpec {
    /// A part with the defaults: light grey polished metal, viewed from the
    /// front-right-top, 40° field of view, the four default lights.
    pub fn new(name: &str, mesh: PartMesh) -> Self {
        SceneSpec {
            name: name.to_string(),
            mesh,
            base_color: [0.8, 0.8, 0.8, 1.0],
            metallic: 1.0,
            roughness: 0.3,
            view_direction: Vec3::new(1.0, 0.9, 1.4),
            yfov: 40f32.to_radians(),
            lights: Vec::new(),
            node_extras: None,
            textures: None,
            colours: None,
        }
    }
}

/// The paper's cube figure is lit by four point lights. This rig places
/// them around a viewer at `centre + dir·distance` (unit `dir`): upper
/// left, upper right, low front and behind, in candela scaled so that the
/// part receives about 3 W/m² from each. `edgeflux render` uses the same
/// rig for a scene without lights.
pub fn paper_lights(centre: Vec3, dir: Vec3, distance: f32) -> Vec<Light> {
    let right = Vec3::Y.cross(dir).try_normalize().unwrap_or(Vec3::X);
    let up = dir.cross(right);
    let d = distance;
    let candela = 683.0 * 3.0 * d * d / 4.0;
    vec![
        Light::Point {
            position: centre + d * (dir - 0.8 * right + 0.9 * up),
            candela,
        },
        Light::Point {
            position: centre + d * (dir + 0.9 * right + 0.6 * up),
            candela,
        },
        Light::Point {
            position: centre + d * (0.8 * dir - 0.6 * up + 0.2 * right),
            candela: candela * 0.6,
        },
        Light::Point {
            position: centre + d * (-dir + 0.7 * up - 0.5 * right),
            candela: candela * 0.8,
        },
    ]
}

/// Rotation taking the local −Z axis (glTF's camera and light direction)
/// to `forward`, keeping local +Y as close to world +Y as possible.
fn look_rotation(forward: Vec3) -> Quat {
    let back = -forward.normalize();
    let up_hint = if back.y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let right = up_hint.cross(back).normalize();
    let up = back.cross(right);
    Quat::from_mat3(&Mat3::from_cols(right, up, back)).normalize()
}

fn bytes_of(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Write `spec` to `path` (`.glb`, or `.gltf` with a `.bin` beside it).
pub fn write_scene(spec: &SceneSpec, path: &Path) -> Result<()> {
    let m = &spec.mesh;
    let (lo, hi) = crate::weld::bounds(&m.positions).unwrap_or((Vec3::ZERO, Vec3::ONE));
    let centre = (lo + hi) / 2.0;
    let radius = (hi - lo).length() / 2.0;
    let distance = radius / (spec.yfov / 2.0).sin() * 1.05;
    let dir = spec.view_direction.normalize();
    let eye = centre + dir * distance;

    let mut bin = bytes_of(
        &m.positions
            .iter()
            .flat_map(|p| p.to_array())
            .collect::<Vec<_>>(),
    );
    let normals_at = bin.len();
    bin.extend(bytes_of(
        &m.normals
            .iter()
            .flat_map(|p| p.to_array())
            .collect::<Vec<_>>(),
    ));
    let indices_at = bin.len();
    bin.extend(m.indices.iter().flat_map(|i| i.to_le_bytes()));
    let n = m.positions.len();
    let indices_end = bin.len();
    // Texture coordinates, then the images (4-byte aligned each).
    let mut extra_views = Vec::new();
    let mut extra_accessors = Vec::new();
    let mut pbr = json!({
        "baseColorFactor": spec.base_color, "metallicFactor": spec.metallic, "roughnessFactor": spec.roughness });
    let mut attributes = json!({ "POSITION": 0, "NORMAL": 1 });
    let (mut images, mut textures) = (Vec::new(), Vec::new());
    if let Some(t) = &spec.textures {
        assert_eq!(t.uvs.len(), n, "one texture coordinate per vertex");
        let at = bin.len();
        bin.extend(bytes_of(
            &t.uvs.iter().flatten().copied().collect::<Vec<_>>(),
        ));
        extra_views.push(
            json!({ "buffer": 0, "byteOffset": at, "byteLength": bin.len() - at, "target": 34962 }),
        );
        extra_accessors
            .push(json!({ "bufferView": 3, "componentType": 5126, "count": n, "type": "VEC2" }));
        attributes["TEXCOORD_0"] = json!(3);
        for (key, png) in [
            ("baseColorTexture", &t.base_color),
            ("metallicRoughnessTexture", &t.metallic_roughness),
        ] {
            let Some(png) = png else { continue };
            let at = bin.len();
            bin.extend_from_slice(png);
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            extra_views.push(json!({ "buffer": 0, "byteOffset": at, "byteLength": png.len() }));
            images
                .push(json!({ "bufferView": 3 + extra_views.len() - 1, "mimeType": "image/png" }));
            textures.push(json!({ "source": images.len() - 1, "sampler": 0 }));
            pbr[key] = json!({ "index": textures.len() - 1 });
        }
    }

    if let Some(colours) = &spec.colours {
        assert_eq!(colours.len(), n, "one colour per vertex");
        let at = bin.len();
        bin.extend(bytes_of(
            &colours.iter().flatten().copied().collect::<Vec<_>>(),
        ));
        extra_views.push(
            json!({ "buffer": 0, "byteOffset": at, "byteLength": bin.len() - at, "target": 34962 }),
        );
        extra_accessors.push(json!({ "bufferView": 3 + extra_views.len() - 1,
                                      "componentType": 5126, "count": n, "type": "VEC3" }));
        attributes["COLOR_0"] = json!(3 + extra_accessors.len() - 1);
    }

    let lights = if spec.lights.is_empty() {
        paper_lights(centre, dir, distance)
    } else {
        spec.lights.clone()
    };

    let mut nodes = vec![json!({ "name": spec.name, "mesh": 0 })];
    if let Some(extras) = &spec.node_extras {
        nodes[0]["extras"] = extras.clone();
    }
    nodes.push(json!({
        "name": "Camera",
        "camera": 0,
        "translation": eye.to_array(),
        "rotation": look_rotation(centre - eye).to_array(),
    }));
    let mut light_defs = Vec::new();
    for (i, light) in lights.iter().enumerate() {
        let (def, node) = match *light {
            Light::Point { position, candela } => (
                json!({ "type": "point", "intensity": candela, "name": format!("Point {i}") }),
                json!({ "translation": position.to_array() }),
            ),
            Light::Spot {
                position,
                target,
                candela,
                inner,
                outer,
            } => (
                json!({ "type": "spot", "intensity": candela, "name": format!("Spot {i}"),
                        "spot": { "innerConeAngle": inner, "outerConeAngle": outer } }),
                json!({ "translation": position.to_array(), "rotation": look_rotation(target - position).to_array() }),
            ),
            Light::Directional { direction, lux } => (
                json!({ "type": "directional", "intensity": lux, "name": format!("Sun {i}") }),
                json!({ "rotation": look_rotation(direction).to_array() }),
            ),
        };
        light_defs.push(def);
        let mut node = node;
        node["name"] = json!(format!("Light {i}"));
        node["extensions"] = json!({ "KHR_lights_punctual": { "light": i } });
        nodes.push(node);
    }
    let node_ids: Vec<usize> = (0..nodes.len()).collect();
    let glb = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("part");
    let mut buffer = json!({ "byteLength": bin.len() });
    if !glb {
        buffer["uri"] = json!(format!("{stem}.bin"));
    }
    let doc = json!({
        "asset": { "version": "2.0", "generator": format!("edgeflux {} parts", env!("CARGO_PKG_VERSION")) },
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": { "KHR_lights_punctual": { "lights": light_defs } },
        "scene": 0,
        "scenes": [{ "name": spec.name, "nodes": node_ids }],
        "nodes": nodes,
        "cameras": [{ "type": "perspective", "name": "Camera",
                      "perspective": { "yfov": spec.yfov, "znear": distance * 0.01, "zfar": distance * 10.0,
                                       "aspectRatio": 4.0 / 3.0 } }],
        "meshes": [{ "name": spec.name, "primitives": [{
            "attributes": attributes, "indices": 2, "material": 0 }] }],
        "materials": [{ "name": format!("{} material", spec.name), "pbrMetallicRoughness": pbr }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo.to_array(), "max": hi.to_array() },
            { "bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5125, "count": m.indices.len(), "type": "SCALAR" },
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": normals_at, "target": 34962 },
            { "buffer": 0, "byteOffset": normals_at, "byteLength": indices_at - normals_at, "target": 34962 },
            { "buffer": 0, "byteOffset": indices_at, "byteLength": indices_end - indices_at, "target": 34963 },
        ],
        "buffers": [buffer],
    });
    let mut doc = doc;
    if !extra_views.is_empty() {
        doc["bufferViews"]
            .as_array_mut()
            .expect("an array")
            .extend(extra_views);
        doc["accessors"]
            .as_array_mut()
            .expect("an array")
            .extend(extra_accessors);
    }
    if !images.is_empty() {
        doc["images"] = json!(images);
        doc["textures"] = json!(textures);
        doc["samplers"] = json!([{}]);
    }
    if glb {
        write_atomic(path, &glb_bytes(&doc, bin))
    } else {
        let dir = path.parent().unwrap_or(Path::new("."));
        write_atomic(&dir.join(format!("{stem}.bin")), &bin)?;
        let mut text = serde_json::to_vec_pretty(&doc).expect("JSON serialises");
        text.push(b'\n');
        write_atomic(path, &text)
    }
}
