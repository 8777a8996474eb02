"""Measurements of Cycles that the code and its tests rely on. Rerun them
with a Python that has bpy (tests/run.sh installs one):

    PYTHON plugins/blender/measure_cycles.py multiscatter
        Cycles' multiscatter GGX factor at normal incidence: a white Glossy
        BSDF plane seen straight down by an orthographic camera, rendered
        with Multiscatter GGX and with GGX at the same seed; the per-pixel
        ratio is the factor 1/E(1, ρ) (src/shade/ggx.rs tests it).
    PYTHON plugins/blender/measure_cycles.py light-tree [--spp N]
        Noise of the four-light cube's face and edge references with and
        without Cycles' light tree: two seeds each, the relative RMSE of
        their difference over covered pixels (why render.py turns it off).
    PYTHON plugins/blender/measure_cycles.py default-surface
        What Cycles shades a glTF primitive without a material with: a
        plane without one, imported by Blender's glTF importer, lit by a sun
        of strength 1 at 30 degrees and seen straight down; its radiance
        against a Diffuse BSDF of colour 0.8, 0.8 cos(30 deg)/pi
        (src/shade/principled.rs, Material::cycles_default_surface).
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from edgeflux_blender import metrics, render  # noqa: E402


def ortho_camera_above(scene, scale):
    """An orthographic camera 5 above the origin looking straight down,
    `scale` wide: it sees only the middle of a plane at z = 0."""
    bpy.ops.object.camera_add(location=(0.0, 0.0, 5.0))
    cam = bpy.context.object
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = scale
    scene.camera = cam


def glossy_plane(rho, distribution, path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.object
    mat = bpy.data.materials.new("glossy")
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    glossy = nodes.new("ShaderNodeBsdfGlossy")
    glossy.distribution = distribution
    glossy.inputs["Roughness"].default_value = rho
    glossy.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    out = nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(glossy.outputs[0], out.inputs[0])
    plane.data.materials.append(mat)
    bpy.ops.object.light_add(type="POINT", location=(0.6, 0.0, 3.0))
    bpy.context.object.data.energy = 100.0
    ortho_camera_above(scene, 0.2)
    render.configure(scene, 8, 8, 4, 1)
    render.render_to(scene, path)
    return metrics.read_exr_rgb(path)[..., 0]


def multiscatter():
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rho in (0.3, 0.5):
            multi = glossy_plane(rho, "MULTI_GGX", os.path.join(tmp, "multi.exr"))
            single = glossy_plane(rho, "GGX", os.path.join(tmp, "single.exr"))
            ratio = multi / single
            out[str(rho)] = {"factor": float(ratio.mean()), "spread": float(ratio.std())}
    return out


def light_tree(spp):
    scene = os.path.join(ROOT, "fixtures", "comparison", "cube_four_lights.glb")
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for tree in (True, False):
            dirs = []
            for seed in (1, 2):
                d = os.path.join(tmp, f"tree{int(tree)}_seed{seed}")
                code = (
                    "import sys; sys.path.insert(0, sys.argv[1]); import reference\n"
                    "from edgeflux_blender import render as R\n"
                    "base = R.configure\n"
                    f"def configure(scene, *a):\n    base(scene, *a); scene.cycles.use_light_tree = {tree}\n"
                    "R.configure = configure\n"
                    "sys.exit(reference.main(sys.argv[2:]))\n"
                )
                subprocess.run([sys.executable, "-c", code, HERE, scene, "--out", d, "--spp", str(spp),
                                "--seed", str(seed), "--layers", "face,edge"], check=True, capture_output=True)
                dirs.append(d)
            for layer in ("face", "edge"):
                a = metrics.read_exr_rgb(os.path.join(dirs[0], f"{layer}.exr"))
                b = metrics.read_exr_rgb(os.path.join(dirs[1], f"{layer}.exr"))
                m = metrics.compare(a, b, metrics.covered(0.5 * (a + b)))
                out[f"light_tree={tree} {layer}"] = {"rel_rmse_of_difference": m["rel_rmse"]}
    return out


def plane_glb_without_material(path):
    """A 2 x 2 plane in glTF's xz plane (Blender's xy), facing +y (up),
    with normals and no material."""
    pos = [(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1)]
    blob = b"".join(struct.pack("<3f", *p) for p in pos)
    blob += b"".join(struct.pack("<3f", 0, 1, 0) for _ in pos)
    blob += struct.pack("<6H", 0, 2, 1, 0, 3, 2) + b"\0\0"
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-1, 0, -1], "max": [1, 0, 1]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(blob)))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(blob), 0x004E4942) + blob)


def default_surface():
    tilt = math.radians(30.0)
    with tempfile.TemporaryDirectory() as tmp:
        glb = os.path.join(tmp, "plane.glb")
        plane_glb_without_material(glb)
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        bpy.ops.import_scene.gltf(filepath=glb)
        plane = next(o for o in scene.objects if o.type == "MESH")
        slots = [None if m is None else m.name for m in plane.data.materials]
        bpy.ops.object.light_add(type="SUN", rotation=(tilt, 0.0, 0.0))
        bpy.context.object.data.energy = 1.0
        ortho_camera_above(scene, 0.5)
        render.configure(scene, 8, 8, 16, 1)
        path = os.path.join(tmp, "plane.exr")
        render.render_to(scene, path)
        rgb = metrics.read_exr_rgb(path)
    expected = 0.8 * math.cos(tilt) / math.pi
    return {
        "material_slots": slots,
        "radiance": float(rgb.mean()),
        "spread": float(rgb.std()),
        "diffuse_0.8_expected": expected,
        "ratio": float(rgb.mean()) / expected,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    sub.add_parser("multiscatter")
    lt = sub.add_parser("light-tree")
    lt.add_argument("--spp", type=int, default=256)
    sub.add_parser("default-surface")
    args = ap.parse_args()
    if args.what == "multiscatter":
        result = multiscatter()
    elif args.what == "light-tree":
        result = light_tree(args.spp)
    else:
        result = default_surface()
    print("EDGEFLUX-JSON " + json.dumps(result, sort_keys=True))


if __name__ == "__main__":
    main()
