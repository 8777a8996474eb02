"""Cycles ground truth for an edgeflux-annotated glTF scene.

    PYTHON plugins/blender/reference.py SCENE.(gltf|glb) --out DIR
        [--width W] [--height H] [--spp N] [--seed S]
        [--spp-face N] [--spp-edge N] [--spp-full N] [--layers face,edge,full]

PYTHON must have bpy (4.5 LTS). The scene is imported with Blender's own
glTF importer, exactly as a Blender user would, and rendered with Cycles on
the CPU (box filter 1 px, direct light only, no adaptive sampling, no
denoising, no clamping, fixed seed) three times:

- DIR/face.exr: the mesh as given, unbevelled (truth for the face layer),
  rendered one light at a time and summed, so that Cycles' pick of one
  light per sample adds no noise (render.render_per_light);
- DIR/edge.exr: the mesh bevelled with the annotated fillets (the Bevel
  modifier's strips moved onto exact circular arcs at every turning angle,
  and given the exact normals of the ideal fillet, which sweep between the
  file's shading normals: fillets.bake_exact_fillets), the original
  faces black but occluding, the fillet faces with the material's specular
  lobe only (truth for the edge-flux layer: fillet radiance premultiplied by
  its pixel coverage);
- DIR/full.exr: the bevelled mesh with every face in its material (truth
  for the composite).

Each EXR has float R, G, B channels in the default layer. DIR/reference.json
records the settings, the fillets (with the edges whose Bevel profile
was not a circle before it was moved onto the arc), render times and the
measured fillet radius of every edge; DIR/edge_ids.exr (channel id) numbers the pixels
of each visible fillet (annotated edge k of the file is k + 1), for per-edge
band flux; DIR/mask_corners.png and DIR/mask_approximate.png
mark the pixels that strict per-pixel checks leave out (around projected
corners, where Cycles cannot converge the glints, and around approximate
edges).
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

from edgeflux_blender import annotation as ann  # noqa: E402
from edgeflux_blender import fillets, masks, render  # noqa: E402

LAYERS = ("face", "edge", "full")


def import_scene(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=os.path.abspath(path))
    return bpy.context.scene


def approximate_by_mesh(placements, infos):
    """Approximate edge indices per annotated mesh index."""
    by_object = {info["object"]: info["approximate"] for info in infos}
    out = {}
    for obj, edges in placements:
        if obj.name in by_object:
            out[edges.mesh_index] = by_object[obj.name]
    return out


def apply_all_fillets(edges_by_mesh):
    """Bevel every annotated mesh; returns (placements, originals, slots, infos)."""
    objects = fillets.find_mesh_objects(edges_by_mesh)
    placements, originals, slots, infos = [], {}, {}, []
    done = set()
    for edges in edges_by_mesh:
        for obj in objects.get(edges.mesh_index, []):
            placements.append((obj, edges))
            if obj.data.name in done:
                continue
            done.add(obj.data.name)
            render.fill_empty_slots(obj)
            originals[obj.name] = list(obj.data.materials)
            slots[obj.name] = render.add_fillet_slot(obj)
            shading = fillets.shading_normals(obj.data, edges)
            surface = fillets.surface_attributes(obj.data)
            info = fillets.apply_fillets(obj, edges, material_index=slots[obj.name])
            corners, moved, worst, projected = fillets.bake_exact_fillets(obj, edges, shading, slots[obj.name],
                                                                          surface)
            # Every fillet is now an exact arc: none is approximate.
            info["profile_approximate"] = info["approximate"]
            info["approximate"] = []
            info["exact_normal_corners"] = corners
            info["arc_vertices_moved"] = moved
            info["arc_largest_move_relative"] = worst
            info["projected_attribute_corners"] = projected
            error, measured = fillets.measure_radius(obj, edges, slots[obj.name], all_edges=True)
            info["radius_relative_error"] = error
            info["radius_edges_measured"] = measured
            info["edges"] = len(edges)
            infos.append(info)
    return placements, originals, slots, infos


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--out", required=True)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--spp", type=int, default=256, help="samples per pixel for every layer")
    ap.add_argument("--spp-face", type=int, help="override --spp for face.exr")
    ap.add_argument("--spp-edge", type=int, help="override --spp for edge.exr (thin fillets need the most)")
    ap.add_argument("--spp-full", type=int, help="override --spp for full.exr")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--layers", default=",".join(LAYERS), help="comma-separated subset of face,edge,full")
    args = ap.parse_args(argv)
    layers = [l for l in args.layers.split(",") if l]
    if any(l not in LAYERS for l in layers):
        ap.error(f"--layers: each must be one of {', '.join(LAYERS)}")
    spp = {l: getattr(args, f"spp_{l}") or args.spp for l in LAYERS}
    if not (1 <= args.width <= 8192 and 1 <= args.height <= 8192 and min(spp.values()) >= 1):
        ap.error("resolution must be 1..8192 and --spp at least 1")
    try:
        edges_by_mesh = ann.read_annotation(args.scene)
    except (ann.AnnotationError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    scene = import_scene(args.scene)
    render.configure(scene, args.width, args.height, spp["face"], args.seed)
    cam = scene.camera
    if cam is None:
        print(f"error: {args.scene}: the scene has no camera", file=sys.stderr)
        return 2
    record = {
        "scene": os.path.basename(args.scene),
        "blender": bpy.app.version_string,
        "width": args.width,
        "height": args.height,
        "spp": spp,
        "seed": args.seed,
        "times": {},
        "fillets": [],
    }
    if "face" in layers:
        scene.cycles.samples = spp["face"]
        t = time.perf_counter()
        record["face_lights"] = render.render_per_light(scene, os.path.join(os.path.abspath(args.out), "face.exr"),
                                                        args.seed)
        record["times"]["face"] = time.perf_counter() - t

    # Bevel every annotated mesh.
    placements, originals, slots, infos = apply_all_fillets(edges_by_mesh)
    record["fillets"] = infos
    if not placements:
        print(f"error: {args.scene}: no Blender object uses an annotated mesh", file=sys.stderr)
        return 2
    for layer in ("full", "edge"):
        if layer not in layers:
            continue
        for obj, _ in placements:
            render.set_layer_materials(obj, originals[obj.name], slots[obj.name], layer)
        scene.cycles.samples = spp[layer]
        t = time.perf_counter()
        render.render_to(scene, os.path.join(os.path.abspath(args.out), f"{layer}.exr"))
        record["times"][layer] = time.perf_counter() - t
    record["masked_pixels"] = masks.write_all(scene, cam, placements, approximate_by_mesh(placements, infos), args.out)
    with open(os.path.join(args.out, "reference.json"), "w") as f:
        json.dump(record, f, indent=2, sort_keys=True)
        f.write("\n")
    print("EDGEFLUX-JSON " + json.dumps(record))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
