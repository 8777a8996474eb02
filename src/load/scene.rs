//! Walking the node hierarchy: which meshes are placed where.

use glam::{Mat4, Quat, Vec3};

use super::Document;
use crate::error::Result;

/// A mesh placed in the world by a node.
#[derive(Clone, Debug)]
pub struct Instance {
    pub node: usize,
    pub mesh: usize,
    /// Mesh units to world units (glTF 2.0 spec, section 3.5.3: the product
    /// of the parents' matrices, each `T·R·S` or the node's `matrix`).
    pub world: Mat4,
}

/// The node's local transform.
fn local_matrix(node: &gltf::json::Node) -> Mat4 {
    if let Some(m) = node.matrix {
        return Mat4::from_cols_array(&m);
    }
    let t = node.translation.map_or(Vec3::ZERO, Vec3::from);
    let r = node
        .rotation
        .map_or(Quat::IDENTITY, |q| Quat::from_array(q.0).normalize());
    let s = node.scale.map_or(Vec3::ONE, Vec3::from);
    Mat4::from_scale_rotation_translation(s, r, t)
}

/// The mesh instances of the default scene (`scene`), or of every scene when
/// there is no default. With no scenes at all, every root node is walked.
///
/// Refuses node cycles and nodes with two parents, which the spec forbids
/// (3.5.1 "Nodes and Hierarchy"), rather than recursing forever.
pub fn walk_scenes(doc: &Document) -> Result<Vec<Instance>> {
    let mut instances = Vec::new();
    for (n, world) in walk_nodes(doc)? {
        if let Some(mesh) = doc.root.nodes[n].mesh {
            if mesh.value() >= doc.root.meshes.len() {
                return Err(doc.invalid(
                    &format!("nodes[{n}].mesh"),
                    format!("mesh {} does not exist", mesh.value()),
                ));
            }
            instances.push(Instance {
                node: n,
                mesh: mesh.value(),
                world,
            });
        }
    }
    Ok(instances)
}

/// Every node of the default scene (or of every scene, or every root node,
/// as [`walk_scenes`]) with its world matrix, depth first in document order.
pub fn walk_nodes(doc: &Document) -> Result<Vec<(usize, Mat4)>> {
    let nodes = &doc.root.nodes;
    let mut roots: Vec<(usize, String)> = Vec::new();
    let scenes: Vec<usize> = match doc.root.scene {
        Some(s) => vec![s.value()],
        None => (0..doc.root.scenes.len()).collect(),
    };
    if doc.root.scenes.is_empty() {
        let mut is_child = vec![false; nodes.len()];
        for node in nodes {
            for c in node.children.iter().flatten() {
                if let Some(flag) = is_child.get_mut(c.value()) {
                    *flag = true;
                }
            }
        }
        roots.extend(
            (0..nodes.len())
                .filter(|&n| !is_child[n])
                .map(|n| (n, format!("nodes[{n}]"))),
        );
    }
    for s in scenes {
        let scene = doc
            .root
            .scenes
            .get(s)
            .ok_or_else(|| doc.invalid("scene", format!("scene {s} does not exist")))?;
        for (i, n) in scene.nodes.iter().enumerate() {
            roots.push((n.value(), format!("scenes[{s}].nodes[{i}]")));
        }
    }
    let mut out = Vec::new();
    for (root, path) in roots {
        // Depth-first with an explicit stack; `on_path` detects cycles.
        let mut visits = vec![0u32; nodes.len()];
        let mut stack = vec![(root, Mat4::IDENTITY, path)];
        while let Some((n, parent, path)) = stack.pop() {
            let node = nodes
                .get(n)
                .ok_or_else(|| doc.invalid(&path, format!("node {n} does not exist")))?;
            visits[n] += 1;
            if visits[n] > 1 {
                return Err(doc.invalid(
                    &format!("nodes[{n}]"),
                    "node is reached twice from one root (a cycle or two parents)".into(),
                ));
            }
            let world = parent * local_matrix(node);
            out.push((n, world));
            for (i, c) in node
                .children
                .as_deref()
                .unwrap_or_default()
                .iter()
                .enumerate()
                .rev()
            {
                stack.push((c.value(), world, format!("nodes[{n}].children[{i}]")));
            }
        }
    }
    Ok(out)
}
