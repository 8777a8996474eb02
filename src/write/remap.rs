//! Removing accessors, buffer views and buffers from a glTF JSON tree, and
//! renumbering every reference to the ones that remain.
//!
//! References are those of the core spec plus the extensions that name
//! accessors or views (EXT_mesh_gpu_instancing, EXT_meshopt_compression,
//! KHR_draco_mesh_compression).

use std::collections::BTreeSet;

use serde_json::Value;

/// Old index → new index after deleting `removed` from a list of `len`.
pub struct Renumber {
    map: Vec<Option<u64>>,
}

impl Renumber {
    pub fn deleting(len: usize, removed: &BTreeSet<usize>) -> Self {
        let mut next = 0u64;
        let map = (0..len)
            .map(|i| {
                if removed.contains(&i) {
                    None
                } else {
                    next += 1;
                    Some(next - 1)
                }
            })
            .collect();
        Renumber { map }
    }

    /// Every index moves up by `by` (an insertion at the front).
    pub fn shifting(len: usize, by: u64) -> Self {
        Renumber {
            map: (0..len as u64).map(|i| Some(i + by)).collect(),
        }
    }

    fn apply(&self, v: &mut Value) {
        if let Some(old) = v.as_u64() {
            if let Some(Some(new)) = self.map.get(old as usize) {
                *v = Value::from(*new);
            }
        }
    }

    fn apply_at(&self, object: &mut Value, key: &str) {
        if let Some(v) = object.get_mut(key) {
            self.apply(v);
        }
    }

    fn apply_all_values(&self, object: Option<&mut Value>) {
        if let Some(Value::Object(map)) = object {
            for v in map.values_mut() {
                self.apply(v);
            }
        }
    }
}

fn each<'a>(json: &'a mut Value, key: &str) -> impl Iterator<Item = &'a mut Value> {
    json.get_mut(key)
        .and_then(Value::as_array_mut)
        .into_iter()
        .flat_map(|a| a.iter_mut())
}

/// Delete the listed entries of the top-level array `key`.
fn delete(json: &mut Value, key: &str, removed: &BTreeSet<usize>) {
    if let Some(list) = json.get_mut(key).and_then(Value::as_array_mut) {
        let mut i = 0;
        list.retain(|_| {
            i += 1;
            !removed.contains(&(i - 1))
        });
    }
}

fn len(json: &Value, key: &str) -> usize {
    json.get(key).and_then(Value::as_array).map_or(0, Vec::len)
}

/// Renumber every reference to an accessor.
pub fn renumber_accessors(json: &mut Value, r: &Renumber) {
    for mesh in each(json, "meshes") {
        for prim in each(mesh, "primitives") {
            r.apply_all_values(prim.get_mut("attributes"));
            r.apply_at(prim, "indices");
            for target in each(prim, "targets") {
                r.apply_all_values(Some(target));
            }
        }
    }
    for skin in each(json, "skins") {
        r.apply_at(skin, "inverseBindMatrices");
    }
    for animation in each(json, "animations") {
        for sampler in each(animation, "samplers") {
            r.apply_at(sampler, "input");
            r.apply_at(sampler, "output");
        }
    }
    for node in each(json, "nodes") {
        let inst = node.pointer_mut("/extensions/EXT_mesh_gpu_instancing/attributes");
        r.apply_all_values(inst);
    }
}

/// Renumber every reference to a buffer view.
pub fn renumber_views(json: &mut Value, r: &Renumber) {
    for accessor in each(json, "accessors") {
        r.apply_at(accessor, "bufferView");
        if let Some(v) = accessor.pointer_mut("/sparse/indices") {
            r.apply_at(v, "bufferView");
        }
        if let Some(v) = accessor.pointer_mut("/sparse/values") {
            r.apply_at(v, "bufferView");
        }
    }
    for image in each(json, "images") {
        r.apply_at(image, "bufferView");
    }
    for mesh in each(json, "meshes") {
        for prim in each(mesh, "primitives") {
            if let Some(d) = prim.pointer_mut("/extensions/KHR_draco_mesh_compression") {
                r.apply_at(d, "bufferView");
            }
        }
    }
}

/// Renumber every reference to a buffer.
pub fn renumber_buffers(json: &mut Value, r: &Renumber) {
    for view in each(json, "bufferViews") {
        r.apply_at(view, "buffer");
        for ext in ["EXT_meshopt_compression", "KHR_meshopt_compression"] {
            if let Some(m) = view.pointer_mut(&format!("/extensions/{ext}")) {
                r.apply_at(m, "buffer");
            }
        }
    }
}

/// Delete accessors and views, renumbering what refers to the rest.
pub fn delete_accessors_and_views(
    json: &mut Value,
    accessors: &BTreeSet<usize>,
    views: &BTreeSet<usize>,
) {
    if !accessors.is_empty() {
        let r = Renumber::deleting(len(json, "accessors"), accessors);
        delete(json, "accessors", accessors);
        renumber_accessors(json, &r);
    }
    if !views.is_empty() {
        let r = Renumber::deleting(len(json, "bufferViews"), views);
        delete(json, "bufferViews", views);
        renumber_views(json, &r);
    }
}

/// Delete buffers, renumbering what refers to the rest.
pub fn delete_buffers(json: &mut Value, buffers: &BTreeSet<usize>) {
    if !buffers.is_empty() {
        let r = Renumber::deleting(len(json, "buffers"), buffers);
        delete(json, "buffers", buffers);
        renumber_buffers(json, &r);
    }
}

/// Insert `buffer` as buffer 0 (a GLB's BIN chunk must be buffer 0),
/// moving every other buffer up by one.
pub fn insert_first_buffer(json: &mut Value, buffer: Value) {
    let r = Renumber::shifting(len(json, "buffers"), 1);
    renumber_buffers(json, &r);
    let obj = json.as_object_mut().expect("glTF root is an object");
    let list = obj
        .entry("buffers")
        .or_insert_with(|| Value::Array(Vec::new()));
    if let Value::Array(list) = list {
        list.insert(0, buffer);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn deleting_renumbers_references() {
        let mut j = json!({
            "meshes": [{"primitives": [{"attributes": {"POSITION": 2}, "indices": 0}]}],
            "accessors": [{"bufferView": 0}, {"bufferView": 1}, {"bufferView": 2}],
            "bufferViews": [{"buffer": 0}, {"buffer": 0}, {"buffer": 1}],
            "buffers": [{"byteLength": 1}, {"byteLength": 2}]
        });
        delete_accessors_and_views(&mut j, &BTreeSet::from([1]), &BTreeSet::from([1]));
        assert_eq!(j["meshes"][0]["primitives"][0]["attributes"]["POSITION"], 1);
        assert_eq!(j["accessors"][1]["bufferView"], 1);
        insert_first_buffer(&mut j, json!({"byteLength": 0}));
        assert_eq!(j["bufferViews"][1]["buffer"], 2);
        assert_eq!(j["buffers"].as_array().unwrap().len(), 3);
    }
}
