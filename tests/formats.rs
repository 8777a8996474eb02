//! The loader accepts what the format allows: every index type, non-indexed
//! primitives, strips and fans, sparse accessors, quantized and normalized
//! positions (KHR_mesh_quantization), data: URIs, several primitives and
//! node transforms. Each variant of a unit box must give 12 convex edges.

mod util;

use base64::Engine;
use serde_json::{json, Value};

/// Corners of a unit box and its 12 outward triangles (6 quads).
fn box_geometry() -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let p: Vec<[f32; 3]> = (0..8)
        .map(|i| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32])
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let t = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (p, t)
}

/// A document builder: appends views to one buffer, written as a data: URI.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8]) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views
            .push(json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() }));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }
    fn accessor(&mut self, a: Value) -> usize {
        self.accessors.push(a);
        self.accessors.len() - 1
    }
    fn positions_f32(&mut self, p: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = p.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let v = self.view(&bytes);
        self.accessor(
            json!({ "bufferView": v, "componentType": 5126, "count": p.len(), "type": "VEC3",
                               "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0] }),
        )
    }
    fn indices(&mut self, idx: &[u32], component: u32) -> usize {
        let bytes: Vec<u8> = match component {
            5121 => idx.iter().map(|&i| i as u8).collect(),
            5123 => idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let v = self.view(&bytes);
        self.accessor(json!({ "bufferView": v, "componentType": component, "count": idx.len(), "type": "SCALAR" }))
    }
    fn document(self, primitives: Vec<Value>, extra: Value) -> Value {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bin)
        );
        let mut doc = json!({
            "asset": { "version": "2.0" },
            "scene": 0,
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "primitives": primitives }],
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [{ "uri": uri, "byteLength": self.bin.len() }],
        });
        if let (Value::Object(d), Value::Object(e)) = (&mut doc, extra) {
            d.extend(e);
        }
        doc
    }
}

fn convex_count(doc: &Value) -> (u64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("variant.gltf");
    std::fs::write(&file, serde_json::to_vec(doc).unwrap()).unwrap();
    let r = util::inspect(&file);
    (
        r["edges"]["convex"].as_u64().unwrap(),
        r["triangles"].as_u64().unwrap(),
    )
}

#[test]
fn every_index_type_and_no_indices() {
    let (p, t) = box_geometry();
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    for component in [5121, 5123, 5125] {
        let mut b = Builder::default();
        let pos = b.positions_f32(&p);
        let ind = b.indices(&flat, component);
        let doc = b.document(
            vec![json!({ "attributes": { "POSITION": pos }, "indices": ind })],
            json!({}),
        );
        assert_eq!(convex_count(&doc), (12, 12), "component type {component}");
    }
    // Non-indexed: three vertices per triangle, split as exporters do.
    let soup: Vec<[f32; 3]> = flat.iter().map(|&i| p[i as usize]).collect();
    let mut b = Builder::default();
    let pos = b.positions_f32(&soup);
    let doc = b.document(
        vec![json!({ "attributes": { "POSITION": pos } })],
        json!({}),
    );
    assert_eq!(convex_count(&doc), (12, 12));
}

#[test]
fn strips_and_fans_become_triangles() {
    let (p, _) = box_geometry();
    let mut b = Builder::default();
    let pos = b.positions_f32(&p);
    // Each face as a fan of its quad, and the top face also as a strip.
    let quads = [
        [0u32, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
    ];
    let mut prims = Vec::new();
    for q in quads {
        let i = b.indices(&q, 5123);
        prims.push(json!({ "attributes": { "POSITION": pos }, "indices": i, "mode": 6 }));
    }
    // Face x = 1 as a strip 1,3,5,7: triangles (1,3,5) and (5,3,7).
    let i = b.indices(&[1, 3, 5, 7], 5123);
    prims.push(json!({ "attributes": { "POSITION": pos }, "indices": i, "mode": 5 }));
    let doc = b.document(prims, json!({}));
    assert_eq!(convex_count(&doc), (12, 12));
}

#[test]
fn sparse_accessors_substitute_values() {
    let (p, t) = box_geometry();
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    let mut b = Builder::default();
    // Base positions with corner 7 wrong (at the origin); the sparse part
    // puts it back at (1, 1, 1).
    let mut wrong = p.clone();
    wrong[7] = [0.0, 0.0, 0.0];
    let bytes: Vec<u8> = wrong
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let base = b.view(&bytes);
    let sparse_idx = b.view(&7u16.to_le_bytes());
    let sparse_val = b.view(
        &[1f32, 1.0, 1.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect::<Vec<_>>(),
    );
    let pos = b.accessor(
        json!({ "bufferView": base, "componentType": 5126, "count": 8, "type": "VEC3",
        "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0],
        "sparse": { "count": 1, "indices": { "bufferView": sparse_idx, "componentType": 5123 },
                    "values": { "bufferView": sparse_val } } }),
    );
    let ind = b.indices(&flat, 5123);
    let doc = b.document(
        vec![json!({ "attributes": { "POSITION": pos }, "indices": ind })],
        json!({}),
    );
    assert_eq!(convex_count(&doc), (12, 12));
}

#[test]
fn quantized_positions_with_khr_mesh_quantization() {
    let (p, t) = box_geometry();
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    for (component, normalized, scale) in [
        (5122u32, true, 32767.0f32),
        (5122, false, 1000.0),
        (5121, true, 255.0),
        (5120, false, 100.0),
    ] {
        let mut b = Builder::default();
        let bytes: Vec<u8> = p
            .iter()
            .flat_map(|c| {
                // Pad each element to 4 bytes, as the extension requires.
                let q: Vec<u8> = match component {
                    5122 => c
                        .iter()
                        .flat_map(|&x| ((x * scale) as i16).to_le_bytes())
                        .chain([0, 0])
                        .collect(),
                    _ => c
                        .iter()
                        .map(|&x| (x * scale) as i8 as u8)
                        .chain([0])
                        .collect(),
                };
                q
            })
            .collect();
        let v = b.view(&bytes);
        let stride = if component == 5122 { 8 } else { 4 };
        b.views[v]["byteStride"] = json!(stride);
        let pos = b.accessor(
            json!({ "bufferView": v, "componentType": component, "normalized": normalized,
            "count": 8, "type": "VEC3", "min": [0, 0, 0], "max": [scale, scale, scale] }),
        );
        let ind = b.indices(&flat, 5123);
        let doc = b.document(
            vec![json!({ "attributes": { "POSITION": pos }, "indices": ind })],
            json!({ "extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"] }),
        );
        assert_eq!(
            convex_count(&doc),
            (12, 12),
            "component {component} normalized {normalized}"
        );
    }
}

#[test]
fn primitives_of_one_mesh_are_welded_together() {
    // Each face its own primitive with its own four vertices.
    let (p, _) = box_geometry();
    let quads = [
        [0u32, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut b = Builder::default();
    let mut prims = Vec::new();
    for q in quads {
        let corners: Vec<[f32; 3]> = q.iter().map(|&i| p[i as usize]).collect();
        let pos = b.positions_f32(&corners);
        let ind = b.indices(&[0, 1, 2, 0, 2, 3], 5121);
        prims.push(json!({ "attributes": { "POSITION": pos }, "indices": ind }));
    }
    let doc = b.document(prims, json!({}));
    assert_eq!(convex_count(&doc), (12, 12));
}

#[test]
fn unknown_required_extension_is_refused_by_name() {
    let (p, t) = box_geometry();
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    let mut b = Builder::default();
    let pos = b.positions_f32(&p);
    let ind = b.indices(&flat, 5123);
    let doc = b.document(
        vec![json!({ "attributes": { "POSITION": pos }, "indices": ind })],
        json!({ "extensionsUsed": ["VENDOR_strange"], "extensionsRequired": ["VENDOR_strange"] }),
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("strange.gltf");
    std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
    let out = util::run(&[&"inspect", &file]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("VENDOR_strange"),
        "{}",
        util::show(&out)
    );
}
