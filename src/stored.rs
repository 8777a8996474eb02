//! Reading an annotation back from a document: the inverse of the writer,
//! used by `inspect` and by the renderer.

use glam::Vec3;
use serde_json::Value;

use crate::annotate::AnnotatedEdge;
use crate::error::Result;
use crate::load::accessor::{read_floats, read_uints};
use crate::load::Document;
use crate::write::EXTRAS_KEY;

/// One mesh's stored annotation.
#[derive(Clone, Debug)]
pub struct StoredMesh {
    pub mesh: usize,
    /// The JSON record (settings, counts, radius statistics, accessors).
    pub record: Value,
    pub edges: Vec<AnnotatedEdge>,
}

impl StoredMesh {
    /// An integer from the record's `counts` object (0 when missing).
    pub fn count(&self, key: &str) -> usize {
        self.record
            .pointer(&format!("/counts/{key}"))
            .and_then(Value::as_u64)
            .unwrap_or(0) as usize
    }
}

/// The stored annotation of every annotated mesh, or `None` when no mesh
/// carries one. Arrays are decoded and checked like any accessor.
pub fn read_stored(doc: &Document) -> Result<Option<Vec<StoredMesh>>> {
    let mut out = Vec::new();
    let meshes = doc
        .json
        .get("meshes")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    for (i, mesh) in meshes.iter().enumerate() {
        let Some(record) = mesh.pointer(&format!("/extras/{EXTRAS_KEY}")) else {
            continue;
        };
        let path = format!("meshes[{i}].extras.{EXTRAS_KEY}");
        let version = record.get("version").and_then(Value::as_u64);
        if version != Some(crate::write::SCHEMA_VERSION) {
            return Err(doc.invalid(&path, format!("unsupported annotation version {version:?}")));
        }
        let n = record
            .get("edge_count")
            .and_then(Value::as_u64)
            .unwrap_or(0) as usize;
        let accessor = |name: &str| -> Result<usize> {
            record
                .pointer(&format!("/accessors/{name}"))
                .and_then(Value::as_u64)
                .map(|a| a as usize)
                .ok_or_else(|| doc.invalid(&path, format!("missing accessor '{name}'")))
        };
        let mut edges = Vec::with_capacity(n);
        if n > 0 {
            let vec3 = |name: &str| -> Result<Vec<Vec3>> {
                let d = read_floats(doc, accessor(name)?, &format!("{path}.accessors.{name}"), 3)?;
                Ok(d.values
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0], c[1], c[2]))
                    .collect())
            };
            let (p0, p1, na, nb) = (
                vec3("p0")?,
                vec3("p1")?,
                vec3("normal_a")?,
                vec3("normal_b")?,
            );
            let radius = read_floats(
                doc,
                accessor("radius")?,
                &format!("{path}.accessors.radius"),
                1,
            )?
            .values;
            let phi =
                read_floats(doc, accessor("phi")?, &format!("{path}.accessors.phi"), 2)?.values;
            let flags = read_uints(
                doc,
                accessor("flags")?,
                &format!("{path}.accessors.flags"),
                1,
            )?
            .values;
            let faces = read_uints(
                doc,
                accessor("faces")?,
                &format!("{path}.accessors.faces"),
                2,
            )?
            .values;
            let lengths = [
                p0.len(),
                p1.len(),
                na.len(),
                nb.len(),
                radius.len(),
                phi.len() / 2,
                flags.len(),
                faces.len() / 2,
            ];
            if lengths.iter().any(|&l| l != n) {
                return Err(doc.invalid(
                    &path,
                    format!("edge_count is {n} but the arrays hold {lengths:?} elements"),
                ));
            }
            for k in 0..n {
                edges.push(AnnotatedEdge {
                    p0: p0[k],
                    p1: p1[k],
                    normal_a: na[k],
                    normal_b: nb[k],
                    radius: radius[k],
                    phi: [phi[2 * k], phi[2 * k + 1]],
                    flags: flags[k] as u8,
                    faces: [faces[2 * k], faces[2 * k + 1]],
                });
            }
        }
        out.push(StoredMesh {
            mesh: i,
            record: record.clone(),
            edges,
        });
    }
    Ok(if out.is_empty() { None } else { Some(out) })
}
