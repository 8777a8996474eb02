//! Stage 1, load: read a `.gltf` or `.glb` and decode its meshes once into
//! edgeflux's own representation ([`Mesh`]), keeping the original document
//! aside ([`Document`]) so the writer can reproduce everything untouched.

pub(crate) mod accessor;
mod container;
mod scene;

use std::path::{Path, PathBuf};

use glam::Vec3;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

pub use container::{
    parse_glb, percent_decode, resolve_uri, stays_inside, BufferSource, Container, ReadOptions,
};
pub use scene::{walk_nodes, walk_scenes, Instance};

use crate::error::{Error, Result};

/// The original document: its JSON (key order kept), the typed view of it,
/// and the bytes of every buffer.
pub struct Document {
    pub file: PathBuf,
    pub container: Container,
    /// The JSON exactly as read, as a tree. The writer edits this.
    pub json: serde_json::Value,
    /// The same JSON, typed.
    pub root: gltf::json::Root,
    pub buffers: Vec<Vec<u8>>,
    pub buffer_sources: Vec<BufferSource>,
}

impl Document {
    /// An [`Error::Invalid`] at `path` in this document.
    pub fn invalid(&self, path: &str, message: String) -> Error {
        Error::Invalid {
            file: self.file.clone(),
            path: path.to_string(),
            message,
        }
    }
}

/// One primitive's place in its decoded [`Mesh`].
#[derive(Clone, Debug)]
pub struct PrimitiveRange {
    /// Index of the primitive in `meshes[m].primitives`.
    pub primitive: usize,
    pub material: Option<usize>,
    /// Range of this primitive's vertices in [`Mesh::positions`].
    pub first_vertex: u32,
    pub vertex_count: u32,
    /// Range of this primitive's triangles in [`Mesh::triangles`].
    pub first_triangle: u32,
    pub triangle_count: u32,
}

/// A glTF mesh decoded into triangles, all primitives concatenated.
///
/// Positions are in mesh (local) units. Triangles index into `positions`
/// and are numbered in primitive order, strips and fans converted; this
/// numbering is the "mesh triangle index" used by the annotation schema.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Index in the document's `meshes` array.
    pub index: usize,
    pub name: Option<String>,
    pub positions: Vec<Vec3>,
    /// Per-vertex normals where every primitive has them, else `None`.
    pub normals: Option<Vec<Vec3>>,
    pub triangles: Vec<[u32; 3]>,
    pub primitives: Vec<PrimitiveRange>,
}

/// A document and its decoded meshes.
pub struct Loaded {
    pub document: Document,
    pub meshes: Vec<Mesh>,
    /// Non-fatal findings, each naming its place: skipped primitives,
    /// unknown optional extensions, ...
    pub warnings: Vec<String>,
}

/// Extensions whose presence in `extensionsRequired` does not stop us from
/// decoding geometry correctly.
const GEOMETRY_SAFE_EXTENSIONS: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
];

/// Extensions known to change how geometry is stored, with a hint.
fn compression_hint(extension: &str) -> Option<&'static str> {
    match extension {
        "KHR_draco_mesh_compression" => Some("Draco-compressed geometry"),
        "EXT_meshopt_compression" | "KHR_meshopt_compression" => Some("meshopt-compressed buffers"),
        _ => None,
    }
}

/// Read and decode `file`: parse the container and JSON, resolve buffers,
/// refuse required extensions that cannot be decoded, then decode every
/// mesh's triangle primitives.
///
/// Errors name the file and the JSON path. Points and lines primitives are
/// skipped with a warning. A file without any triangles is an error.
pub fn load(file: &Path, options: &ReadOptions) -> Result<Loaded> {
    let raw = container::read_file(file, options)?;
    let json = raw.json;
    let root: gltf::json::Root =
        serde_json::from_slice(&raw.json_text).map_err(|e| Error::Json {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
    let document = Document {
        file: file.to_path_buf(),
        container: raw.container,
        json,
        root,
        buffers: raw.buffers,
        buffer_sources: raw.buffer_sources,
    };
    let mut warnings = Vec::new();
    for (i, ext) in document.root.extensions_required.iter().enumerate() {
        if let Some(hint) = compression_hint(ext) {
            return Err(Error::UnsupportedExtension {
                file: file.to_path_buf(),
                extension: ext.clone(),
                hint: format!(" ({hint}); decompress it first, e.g. with gltf-transform"),
            });
        }
        if !GEOMETRY_SAFE_EXTENSIONS.contains(&ext.as_str()) {
            return Err(Error::UnsupportedExtension {
                file: file.to_path_buf(),
                extension: ext.clone(),
                hint: format!(" (extensionsRequired[{i}] is not known to edgeflux)"),
            });
        }
    }
    for ext in &document.root.extensions_used {
        if compression_hint(ext).is_some() && !document.root.extensions_required.contains(ext) {
            warnings.push(format!(
                "extensionsUsed: {ext} is optional here; the uncompressed fallback is used"
            ));
        }
    }
    if document.root.meshes.is_empty() {
        return Err(Error::Empty {
            file: file.to_path_buf(),
            message: "the file has no meshes".into(),
        });
    }
    let mut meshes = Vec::with_capacity(document.root.meshes.len());
    for index in 0..document.root.meshes.len() {
        meshes.push(decode_mesh(
            &document,
            index,
            options.normals,
            &mut warnings,
        )?);
    }
    if meshes.iter().all(|m| m.triangles.is_empty()) {
        return Err(Error::Empty {
            file: file.to_path_buf(),
            message: "no mesh has any triangles".into(),
        });
    }
    Ok(Loaded {
        document,
        meshes,
        warnings,
    })
}

/// Convert a primitive's vertex sequence into triangles (glTF 2.0 spec,
/// section 3.7.2.1 "Topology Types"). Strips alternate winding so that every
/// triangle keeps the orientation of the first.
fn triangulate(mode: Mode, sequence: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::Triangles => sequence
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        Mode::TriangleStrip => (2..sequence.len())
            .map(|i| {
                let (a, b, c) = (sequence[i - 2], sequence[i - 1], sequence[i]);
                if i % 2 == 0 {
                    [a, b, c]
                } else {
                    [b, a, c]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..sequence.len())
            .map(|i| [sequence[0], sequence[i - 1], sequence[i]])
            .collect(),
        _ => Vec::new(),
    }
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

fn decode_mesh(
    doc: &Document,
    index: usize,
    with_normals: bool,
    warnings: &mut Vec<String>,
) -> Result<Mesh> {
    let json_mesh = &doc.root.meshes[index];
    let mut mesh = Mesh {
        index,
        name: json_mesh.name.clone(),
        ..Mesh::default()
    };
    let mut normals = with_normals.then(Vec::new);
    for (p, primitive) in json_mesh.primitives.iter().enumerate() {
        let path = format!("meshes[{index}].primitives[{p}]");
        let named = match &json_mesh.name {
            Some(name) => format!("{path} (mesh '{name}')"),
            None => path.clone(),
        };
        let Checked::Valid(mode) = primitive.mode else {
            return Err(doc.invalid(&path, "invalid mode".into()));
        };
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            warnings.push(format!(
                "{named}: {} primitive skipped (only triangles carry edges)",
                mode_name(mode)
            ));
            continue;
        }
        let Some(position) = primitive
            .attributes
            .get(&Checked::Valid(Semantic::Positions))
        else {
            warnings.push(format!("{named}: no POSITION attribute, skipped"));
            continue;
        };
        let positions = accessor::read_floats(
            doc,
            position.value(),
            &format!("{path}.attributes.POSITION"),
            3,
        )?;
        let vertex_count = positions.count;
        let sequence = match primitive.indices {
            Some(indices) => {
                let ipath = format!("{path}.indices");
                let list = accessor::read_indices(doc, indices.value(), &ipath)?;
                if let Some(bad) = list.iter().position(|&i| i as usize >= vertex_count) {
                    return Err(doc.invalid(
                        &format!("{ipath} (accessors[{}])", indices.value()),
                        format!("index {} at element {bad} is out of range: POSITION has {vertex_count} vertices", list[bad]),
                    ));
                }
                list
            }
            None => (0..vertex_count as u32).collect(),
        };
        if mode == Mode::Triangles && sequence.len() % 3 != 0 {
            warnings.push(format!(
                "{named}: {} indices is not a multiple of 3; the last {} ignored",
                sequence.len(),
                sequence.len() % 3
            ));
        }
        let base = mesh.positions.len() as u32;
        let first_triangle = mesh.triangles.len() as u32;
        let triangles = triangulate(mode, &sequence);
        mesh.triangles.extend(
            triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
        mesh.positions.extend(
            positions
                .values
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        match (
            primitive.attributes.get(&Checked::Valid(Semantic::Normals)),
            normals.as_mut(),
        ) {
            (Some(n), Some(list)) => {
                let decoded =
                    accessor::read_floats(doc, n.value(), &format!("{path}.attributes.NORMAL"), 3)?;
                if decoded.count != vertex_count {
                    return Err(doc.invalid(
                        &path,
                        format!(
                            "NORMAL has {} elements but POSITION has {vertex_count}",
                            decoded.count
                        ),
                    ));
                }
                list.extend(
                    decoded
                        .values
                        .chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2]).normalize_or_zero()),
                );
            }
            _ => normals = None,
        }
        mesh.primitives.push(PrimitiveRange {
            primitive: p,
            material: primitive.material.map(|m| m.value()),
            first_vertex: base,
            vertex_count: vertex_count as u32,
            first_triangle,
            triangle_count: triangles.len() as u32,
        });
    }
    mesh.normals = normals.filter(|n| n.len() == mesh.positions.len());
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_keep_orientation() {
        let t = triangulate(Mode::TriangleStrip, &[0, 1, 2, 3]);
        assert_eq!(t, vec![[0, 1, 2], [2, 1, 3]]);
        let f = triangulate(Mode::TriangleFan, &[0, 1, 2, 3]);
        assert_eq!(f, vec![[0, 1, 2], [0, 2, 3]]);
    }
}
