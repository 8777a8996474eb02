//! Stage 6, write: store the annotation in the original document and write
//! it as `.gltf` or `.glb` (by the output's extension), atomically.
//!
//! The annotation lives under [`EXTRAS_KEY`] in each mesh's `extras`; the
//! per-edge arrays go into a binary buffer through accessors (schema:
//! `schema/edgeflux_v1.schema.json`). Everything else is kept: the JSON is
//! edited in place with its key order, and buffers we do not touch are
//! written back byte for byte (or left where they are, for external files).
//! Annotating an annotated file first removes the old annotation, so the
//! result of annotating twice is byte-identical to annotating once.

mod remap;

use std::borrow::Cow;
use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

use serde_json::{json, Map, Value};

use crate::annotate::{AnnotatedEdge, Annotation, MeshAnnotation};
use crate::error::{Error, Result};
use crate::load::{percent_decode, stays_inside, BufferSource, Container, Document};

/// The namespaced, versioned key under `meshes[i].extras`.
pub const EXTRAS_KEY: &str = "edgeflux_v1";
/// Schema version stored in the annotation.
pub const SCHEMA_VERSION: u64 = 1;

/// The per-edge arrays, in storage order: (name, glTF type, component type).
const ARRAYS: [(&str, &str, u32); 8] = [
    ("p0", "VEC3", 5126),
    ("p1", "VEC3", 5126),
    ("normal_a", "VEC3", 5126),
    ("normal_b", "VEC3", 5126),
    ("radius", "SCALAR", 5126),
    ("phi", "VEC2", 5126),
    ("flags", "SCALAR", 5121),
    ("faces", "VEC2", 5125),
];

fn edge_bytes(name: &str, e: &AnnotatedEdge, out: &mut Vec<u8>) {
    let f = |out: &mut Vec<u8>, v: &[f32]| v.iter().for_each(|x| out.extend(x.to_le_bytes()));
    match name {
        "p0" => f(out, &e.p0.to_array()),
        "p1" => f(out, &e.p1.to_array()),
        "normal_a" => f(out, &e.normal_a.to_array()),
        "normal_b" => f(out, &e.normal_b.to_array()),
        "radius" => f(out, &[e.radius]),
        "phi" => f(out, &e.phi),
        "flags" => out.push(e.flags),
        _ => e.faces.iter().for_each(|x| out.extend(x.to_le_bytes())),
    }
}

/// Options for [`write()`].
#[derive(Clone, Debug, Default)]
pub struct WriteOptions {
    /// Allow the output to be the input file itself.
    pub in_place: bool,
}

/// Output container chosen from the extension: `.glb` or `.gltf`.
pub fn container_for(out: &Path) -> Result<Container> {
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("glb") => Ok(Container::Glb),
        Some("gltf") => Ok(Container::Json),
        _ => Err(Error::Options(format!(
            "{}: output must end in .gltf or .glb (the format follows the extension)",
            out.display()
        ))),
    }
}

fn pad4(bytes: &mut Vec<u8>, with: u8) {
    while bytes.len() % 4 != 0 {
        bytes.push(with);
    }
}

/// Lexically normalise an absolute path (remove `.` and `..`).
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

fn absolute(path: &Path) -> PathBuf {
    let p = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    normalise(&p)
}

/// `target` relative to directory `base`, both absolute, with `/`.
fn relative_uri(target: &Path, base: &Path) -> String {
    let t: Vec<_> = target.components().collect();
    let b: Vec<_> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".into(); b.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    encode_uri(&parts.join("/"))
}

/// Percent-encode the characters of a file name that a URI cannot hold.
fn encode_uri(name: &str) -> String {
    name.replace('%', "%25").replace(' ', "%20")
}

/// What an earlier annotation occupies, read from its extras.
#[derive(Default)]
struct Previous {
    accessors: BTreeSet<usize>,
    views: BTreeSet<usize>,
    /// (buffer, start, end, byte length before we appended).
    storage: Option<(usize, u64, u64, u64)>,
}

fn find_previous(json: &Value) -> Previous {
    let mut prev = Previous::default();
    let accessors = json.get("accessors").and_then(Value::as_array);
    for mesh in json
        .get("meshes")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let Some(ours) = mesh.pointer(&format!("/extras/{EXTRAS_KEY}")) else {
            continue;
        };
        for (_, a) in ours
            .get("accessors")
            .and_then(Value::as_object)
            .into_iter()
            .flatten()
        {
            if let Some(a) = a.as_u64() {
                prev.accessors.insert(a as usize);
                if let Some(view) = accessors
                    .and_then(|l| l.get(a as usize))
                    .and_then(|x| x.get("bufferView"))
                    .and_then(Value::as_u64)
                {
                    prev.views.insert(view as usize);
                }
            }
        }
        if let Some(s) = ours.get("storage") {
            let g = |k: &str| s.get(k).and_then(Value::as_u64);
            if let (Some(b), Some(st), Some(en), Some(l)) =
                (g("buffer"), g("start"), g("end"), g("previous_byte_length"))
            {
                prev.storage = Some((b as usize, st, en, l));
            }
        }
    }
    prev
}

/// Bytes to write, as pieces: untouched buffers are borrowed from the
/// input document, never copied.
pub type Pieces<'a> = Vec<Cow<'a, [u8]>>;

/// The output's files: the main file's bytes and any sidecar buffers.
pub struct Output<'a> {
    pub main: Pieces<'a>,
    /// (path, bytes) of `.bin` files to write beside the main file.
    pub sidecars: Vec<(PathBuf, Pieces<'a>)>,
    /// Non-fatal findings (e.g. a mesh whose extras is not an object).
    pub warnings: Vec<String>,
}

/// Build the annotated document for output path `out` (which decides the
/// container and where sidecar files go), without writing anything.
pub fn build<'a>(doc: &'a Document, annotation: &Annotation, out: &Path) -> Result<Output<'a>> {
    let container = container_for(out)?;
    let mut json = doc.json.clone();
    let mut warnings = Vec::new();
    // Bytes of each buffer, up to its declared length.
    let mut bytes: Vec<Cow<'a, [u8]>> = doc
        .buffers
        .iter()
        .zip(&doc.root.buffers)
        .map(|(data, declared)| Cow::Borrowed(&data[..declared.byte_length.0 as usize]))
        .collect();

    // 1. Remove an earlier annotation, and the bytes it appended.
    let prev = find_previous(&json);
    remap::delete_accessors_and_views(&mut json, &prev.accessors, &prev.views);
    if let Some((b, start, end, before)) = prev.storage {
        let declared = json
            .pointer(&format!("/buffers/{b}/byteLength"))
            .and_then(Value::as_u64);
        if declared == Some(end) && start >= before {
            if let Some(data) = bytes.get_mut(b) {
                match data {
                    Cow::Borrowed(d) => *d = &d[..(before as usize).min(d.len())],
                    Cow::Owned(d) => d.truncate(before as usize),
                }
            }
            if let Some(buffer) = json.pointer_mut(&format!("/buffers/{b}")) {
                buffer["byteLength"] = json!(before);
            }
            // A buffer that held only our data and is now unused goes too.
            let used = json
                .get("bufferViews")
                .and_then(Value::as_array)
                .is_some_and(|v| {
                    v.iter()
                        .any(|view| view.get("buffer").and_then(Value::as_u64) == Some(b as u64))
                });
            let is_glb_bin = b == 0 && json.pointer("/buffers/0/uri").is_none();
            if before == 0 && !used && !is_glb_bin {
                remap::delete_buffers(&mut json, &BTreeSet::from([b]));
                bytes.remove(b);
            }
        }
    }
    for mesh in json
        .get_mut("meshes")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
    {
        if let Some(Value::Object(extras)) = mesh.get_mut("extras") {
            extras.shift_remove(EXTRAS_KEY);
        }
    }

    // 2. Where the file's own data goes:
    //    - for .glb, buffer 0 becomes the BIN chunk, byte for byte, when it
    //      was a file or a data: URI;
    //    - for .gltf, a GLB's BIN chunk becomes `<stem>.bin` beside it;
    //    - external files (buffers, images) are copied beside an output in
    //      another directory, under the same relative URI.
    let in_dir = absolute(doc.file.parent().unwrap_or(Path::new(".")));
    let out_abs = absolute(out);
    let out_dir = out_abs.parent().map(Path::to_path_buf).unwrap_or_default();
    let stem = out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("out")
        .to_string();
    let mut sidecars: Vec<(PathBuf, Pieces<'a>)> = Vec::new();
    let buffer_count = json
        .get("buffers")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    if container == Container::Glb && buffer_count > 0 {
        if let Some(Value::Object(first)) = json.pointer_mut("/buffers/0") {
            first.shift_remove("uri");
        }
    }
    let glb_bin_is_first = buffer_count > 0 && json.pointer("/buffers/0/uri").is_none();
    if container == Container::Json && glb_bin_is_first {
        let name = format!("{stem}.bin");
        json["buffers"][0]["uri"] = json!(encode_uri(&name));
        sidecars.push((out_dir.join(&name), vec![std::mem::take(&mut bytes[0])]));
    }
    if in_dir != out_dir {
        for key in ["buffers", "images"] {
            let items = json.get_mut(key).and_then(Value::as_array_mut);
            for (i, item) in items.into_iter().flatten().enumerate() {
                let Some(uri) = item.get("uri").and_then(Value::as_str) else {
                    continue;
                };
                if uri.starts_with("data:") || (key == "buffers" && glb_bin_is_first && i == 0) {
                    continue;
                }
                let Some(decoded) = percent_decode(uri) else {
                    continue;
                };
                let source = normalise(&in_dir.join(&decoded));
                let data = if key == "buffers" {
                    Some(bytes[i].clone())
                } else {
                    std::fs::read(&source).ok().map(Cow::Owned)
                };
                match data {
                    Some(data) if stays_inside(Path::new(&decoded)) => {
                        sidecars.push((out_dir.join(&decoded), vec![data]));
                    }
                    _ => {
                        if key == "images" && !source.exists() {
                            warnings.push(format!("{key}[{i}]: '{uri}' not found; its URI now points at where it was expected"));
                        }
                        item["uri"] = json!(relative_uri(&source, &out_dir));
                    }
                }
            }
        }
    }
    let any_edges = annotation.meshes.iter().any(|m| !m.edges.is_empty());
    let mut records: Vec<(usize, Map<String, Value>)> = Vec::new();
    let mut storage = Value::Null;
    // The buffer that receives our arrays: a GLB's BIN chunk (buffer 0,
    // created if missing), or for .gltf a dedicated `<stem>.edgeflux.bin`.
    let mut ours: Option<Pieces<'a>> = None;
    if any_edges {
        let target = match container {
            Container::Glb => {
                if !glb_bin_is_first {
                    remap::insert_first_buffer(&mut json, json!({ "byteLength": 0 }));
                    bytes.insert(0, Cow::Borrowed(&[]));
                }
                0
            }
            Container::Json => {
                let root = json.as_object_mut().expect("glTF root is an object");
                let list = root
                    .entry("buffers")
                    .or_insert_with(|| Value::Array(Vec::new()));
                let Value::Array(list) = list else {
                    unreachable!("buffers checked to be an array when read")
                };
                list.push(
                    json!({ "uri": encode_uri(&format!("{stem}.edgeflux.bin")), "byteLength": 0 }),
                );
                bytes.push(Cow::Borrowed(&[]));
                list.len() - 1
            }
        };
        let before = json
            .pointer(&format!("/buffers/{target}/byteLength"))
            .and_then(Value::as_u64)
            .unwrap_or(0);

        // 3. Append the per-edge arrays: one view and one accessor per array.
        // The buffer's bytes stay borrowed; ours go into `data`, which
        // follows them (starting with the padding to a multiple of 4).
        let prefix = std::mem::take(&mut bytes[target]);
        let base = prefix.len();
        let mut data = vec![0u8; (4 - base % 4) % 4];
        let start = (base + data.len()) as u64;
        let mut views = json
            .get("bufferViews")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let mut accessors = json
            .get("accessors")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        for mesh in annotation.meshes.iter().filter(|m| !m.edges.is_empty()) {
            let mut ids = Map::new();
            for (name, kind, component) in ARRAYS {
                while (base + data.len()) % 4 != 0 {
                    data.push(0);
                }
                let offset = data.len();
                for e in &mesh.edges {
                    edge_bytes(name, e, &mut data);
                }
                views.push(json!({
                    "buffer": target,
                    "byteOffset": base + offset,
                    "byteLength": data.len() - offset,
                    "name": format!("edgeflux {name}"),
                }));
                accessors.push(json!({
                    "bufferView": views.len() - 1,
                    "componentType": component,
                    "count": mesh.edges.len(),
                    "type": kind,
                    "name": format!("edgeflux {name}"),
                }));
                ids.insert(name.to_string(), json!(accessors.len() - 1));
            }
            records.push((mesh.mesh, ids));
        }
        let end = (base + data.len()) as u64;
        storage =
            json!({ "buffer": target, "start": start, "end": end, "previous_byte_length": before });
        json["buffers"][target]["byteLength"] = json!(end);
        let root = json.as_object_mut().expect("glTF root is an object");
        root.insert("bufferViews".into(), Value::Array(views));
        root.insert("accessors".into(), Value::Array(accessors));
        ours = Some(vec![prefix, Cow::Owned(data)]);
    }

    // 4. The annotation itself, on each mesh (also those without edges).
    for m in &annotation.meshes {
        let ids = records
            .iter()
            .find(|(i, _)| *i == m.mesh)
            .map(|(_, ids)| ids.clone())
            .unwrap_or_default();
        let record = mesh_record(m, &annotation.options, ids, &storage);
        let slot = &mut json["meshes"][m.mesh];
        let extras = slot
            .as_object_mut()
            .expect("meshes are objects")
            .entry("extras")
            .or_insert_with(|| Value::Object(Map::new()));
        match extras {
            Value::Object(map) => {
                map.insert(EXTRAS_KEY.into(), record);
            }
            _ => warnings.push(format!(
                "meshes[{}].extras is not a JSON object, so the annotation of this mesh could not be stored",
                m.mesh
            )),
        }
    }

    // 5. Serialise.
    let main = match container {
        Container::Json => {
            if let Some(data) = ours {
                sidecars.push((out_dir.join(format!("{stem}.edgeflux.bin")), data));
            }
            let mut text = serde_json::to_vec_pretty(&json).expect("JSON serialises");
            text.push(b'\n');
            vec![Cow::Owned(text)]
        }
        Container::Glb => {
            let bin = match ours {
                Some(pieces) => pieces,
                None if glb_bin_is_first => vec![std::mem::take(&mut bytes[0])],
                None => Vec::new(),
            };
            let length = bin.iter().map(|p| p.len()).sum();
            let (head, tail) = glb_frame(&json, length);
            let mut main = vec![Cow::Owned(head)];
            main.extend(bin);
            main.push(Cow::Owned(tail));
            main
        }
    };
    Ok(Output {
        main,
        sidecars,
        warnings,
    })
}

/// The frame of a GLB (glTF 2.0 spec, section 4.4) whose BIN chunk holds
/// `bin_len` bytes: the header, the JSON chunk (padded with spaces) and the
/// BIN chunk's header, then the zeros that pad the BIN chunk to 4 bytes.
pub fn glb_frame(json: &Value, bin_len: usize) -> (Vec<u8>, Vec<u8>) {
    let mut text = serde_json::to_vec(json).expect("JSON serialises");
    pad4(&mut text, b' ');
    let padded = bin_len.div_ceil(4) * 4;
    let total = 12 + 8 + text.len() + if bin_len == 0 { 0 } else { 8 + padded };
    let mut head = Vec::with_capacity(28 + text.len());
    head.extend(b"glTF");
    head.extend(2u32.to_le_bytes());
    head.extend((total as u32).to_le_bytes());
    head.extend((text.len() as u32).to_le_bytes());
    head.extend(b"JSON");
    head.extend(&text);
    if bin_len > 0 {
        head.extend((padded as u32).to_le_bytes());
        head.extend(b"BIN\0");
    }
    (head, vec![0u8; padded - bin_len])
}

/// A whole GLB file from its JSON and BIN chunk.
pub fn glb_bytes(json: &Value, bin: Vec<u8>) -> Vec<u8> {
    let (mut glb, tail) = glb_frame(json, bin.len());
    glb.extend(bin);
    glb.extend(tail);
    glb
}

/// The JSON record stored under `meshes[i].extras.edgeflux_v1`.
fn mesh_record(
    m: &MeshAnnotation,
    options: &crate::annotate::AnnotateOptions,
    accessors: Map<String, Value>,
    storage: &Value,
) -> Value {
    let stats = m.radius_stats();
    let radius_mode = match options.radius {
        crate::annotate::RadiusSpec::Absolute(r) => json!({ "absolute": r }),
        crate::annotate::RadiusSpec::Relative(f) => json!({ "relative_to_bbox_diagonal": f }),
    };
    json!({
        "version": SCHEMA_VERSION,
        "generator": format!("edgeflux {}", env!("CARGO_PKG_VERSION")),
        "frame": "T = normalize(p1 - p0); U = normal_a; W = cross(T, U); N(phi) = cos(phi) U + sin(phi) W; N(phi1) = normal_b",
        "settings": {
            "angle_deg": options.angle_deg,
            "weld_tolerance": m.weld_tolerance,
            "shading_normals": m.shading_normals,
            "default_radius": m.default_radius,
            "radius": radius_mode,
        },
        "edge_count": m.edges.len(),
        "counts": {
            "convex": m.counts.convex,
            "concave": m.counts.concave,
            "boundary": m.counts.boundary,
            "non_manifold": m.counts.non_manifold,
            "clamped": m.clamped,
            "degenerate_triangles": m.counts.degenerate_triangles,
            "inconsistent_winding": m.counts.inconsistent_winding,
            "smooth_shaded": m.counts.smooth_shaded,
        },
        "radius_stats": { "min": stats.min, "max": stats.max, "mean": stats.mean },
        "accessors": accessors,
        "storage": storage,
    })
}

/// Write `bytes` to `path` atomically: a temporary file in the same
/// directory, then renamed over the target, so a reader sees the old file
/// or the new one, never a part. On failure the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_pieces_atomic(path, &[Cow::Borrowed(bytes)])
}

/// [`write_atomic`] for bytes given as pieces.
pub fn write_pieces_atomic(path: &Path, pieces: &[Cow<[u8]>]) -> Result<()> {
    use std::io::Write;
    let err = |source| Error::Write {
        file: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        for piece in pieces {
            f.write_all(piece)?;
        }
        f.flush()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// Annotated output of `doc` to `out`: build it, check it would not
/// overwrite an input, then write sidecars and the main file atomically.
pub fn write(
    doc: &Document,
    annotation: &Annotation,
    out: &Path,
    options: &WriteOptions,
) -> Result<Vec<String>> {
    let output = build(doc, annotation, out)?;
    let input = absolute(&doc.file);
    if absolute(out) == input && !options.in_place {
        return Err(Error::Options(format!(
            "{}: output is the input; pass --in-place to overwrite it",
            out.display()
        )));
    }
    for (path, _) in &output.sidecars {
        let p = absolute(path);
        let ours = p.to_string_lossy().ends_with(".edgeflux.bin");
        let is_input = p == input
            || doc
                .buffer_sources
                .iter()
                .any(|s| matches!(s, BufferSource::External(e) if absolute(e) == p));
        if is_input && !(ours && options.in_place) {
            return Err(Error::Options(format!(
                "{}: writing this buffer would overwrite one of the input's files; choose another output name",
                path.display()
            )));
        }
    }
    for (path, pieces) in &output.sidecars {
        write_pieces_atomic(path, pieces)?;
    }
    write_pieces_atomic(out, &output.main)?;
    Ok(output.warnings)
}
