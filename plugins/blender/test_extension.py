"""Headless test of the Blender extension (run by tests/blender.rs).

    PYTHON plugins/blender/test_extension.py ANNOTATED.glb LAYERS.exr

Builds the extension zip, installs and enables it with Blender's own
extension machinery, then: imports the annotated glTF with Blender's
importer and runs edgeflux.apply_fillets (a Bevel modifier with one weight
per annotated edge, and more geometry after evaluation); runs
edgeflux.load_layers on an edgeflux EXR (compositor nodes with the gain).
Prints EDGEFLUX-JSON with what it found; exits non-zero on failure.
"""
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import bpy  # noqa: E402

import build_extension  # noqa: E402
from edgeflux_blender import annotation  # noqa: E402


def main(scene_path, exr_path):
    result = {}
    zip_path = build_extension.build(tempfile.mkdtemp())
    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
        result["installed_as"] = "extension"
    except Exception as e:  # the module form of bpy may lack a user repository
        result["install_error"] = str(e)
    if not hasattr(bpy.ops.edgeflux, "apply_fillets") or "apply_fillets" not in dir(bpy.ops.edgeflux):
        import edgeflux_blender

        edgeflux_blender.register()
        result["installed_as"] = "module"
    bpy.ops.import_scene.gltf(filepath=os.path.abspath(scene_path))
    status = bpy.ops.edgeflux.apply_fillets(filepath=os.path.abspath(scene_path))
    result["apply_status"] = list(status)
    meshes = annotation.read_annotation(scene_path)
    total = sum(len(m) for m in meshes)
    obj = next(o for o in bpy.data.objects if o.type == "MESH")
    mod = obj.modifiers.get("edgeflux fillets")
    weights = obj.data.attributes.get("bevel_weight_edge")
    weighted = sum(1 for d in weights.data if d.value > 0) if weights else 0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph).to_mesh()
    result.update({
        "modifier": mod is not None and mod.type == "BEVEL",
        "annotated_edges": total,
        "weighted_edges": weighted,
        "vertices_before": len(obj.data.vertices),
        "vertices_after": len(evaluated.vertices),
    })
    obj.evaluated_get(depsgraph).to_mesh_clear()
    status = bpy.ops.edgeflux.load_layers(filepath=os.path.abspath(exr_path), gain=2.5)
    result["load_status"] = list(status)
    tree = bpy.context.scene.node_tree
    gain = tree.nodes.get("edgeflux edge gain")
    result["gain"] = gain.outputs[0].default_value if gain else None
    result["layer_outputs"] = [o.name for o in tree.nodes["edgeflux layers"].outputs] if "edgeflux layers" in tree.nodes else []
    ok = (result["apply_status"] == ["FINISHED"] and result["modifier"] and weighted == total
          and result["vertices_after"] > result["vertices_before"] and result["load_status"] == ["FINISHED"]
          and abs((result["gain"] or 0) - 2.5) < 1e-6 and {"face", "edge", "composite"} <= set(result["layer_outputs"]))
    result["ok"] = bool(ok)
    print("EDGEFLUX-JSON " + json.dumps(result))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
