"""Cycles ground truth for an edgeflux-annotated glTF scene.

    PYTHON plugins/blender/reference.py SCENE.(gltf|glb) --out DIR
        [--width W] [--height H] [--spp N] [--seed S]
        [--spp-face N] [--spp-edge N] [--spp-full N] [--layers face,edge,full]

PYTHON must have bpy (4.5 LTS). The scene is imported with Blender's own
glTF importer, exactly as a Blender user would, and rendered with Cycles on
the CPU (box filter 1 px, direct light only, no adaptive sampling, no
denoising, no clamping, fixed seed) three times:

- DIR/face.exr: the mesh as given, unbevelled (truth for the face layer);
- DIR/edge.exr: the mesh bevelled with the annotated fillets, the original
  faces black but occluding, the fillet faces with the material's specular
  lobe only (truth for the edge-flux layer: fillet radiance premultiplied by
  its pixel coverage);
- DIR/full.exr: the bevelled mesh with every face in its material (truth
  for the composite).

Each EXR has float R, G, B channels in the default layer. DIR/reference.json
records the settings, the fillets (which edges are only approximate: the
Bevel modifier's profile is a circle only at 90°), render times and the
measured fillet radius; DIR/edge_ids.exr (channel id) numbers the pixels
of each visible fillet (annotated edge k of the file is k + 1), for per-edge
band flux; DIR/mask_corners.png and DIR/mask_approximate.png
mark the pixels that strict per-pixel checks leave out (around projected
corners, where Cycles cannot converge the glints, and around approximate
edges).
"""
import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from bpy_extras.object_utils import world_to_camera_view  # noqa: E402
from mathutils import Vector  # noqa: E402

from edgeflux_blender import annotation as ann  # noqa: E402
from edgeflux_blender import fillets, render  # noqa: E402
from edgeflux_blender.png import write_gray_png  # noqa: E402

LAYERS = ("face", "edge", "full")


def import_scene(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=os.path.abspath(path))
    return bpy.context.scene


def pixel_footprint(scene, cam, world_point):
    """World size of one pixel at `world_point` (perspective or ortho)."""
    height = scene.render.resolution_y
    if cam.data.type == "ORTHO":
        scale = cam.data.ortho_scale
        aspect = scene.render.resolution_x / height
        return scale / max(aspect, 1.0) / height if cam.data.sensor_fit != "VERTICAL" else scale / height
    depth = (cam.matrix_world.inverted() @ world_point).z
    return 2.0 * abs(depth) * math.tan(cam.data.angle_y / 2.0) / height


def project(scene, cam, world_point):
    v = world_to_camera_view(scene, cam, world_point)
    return v.x * scene.render.resolution_x, (1.0 - v.y) * scene.render.resolution_y


def masks(scene, cam, placements, info):
    """Masks of pixels to leave out of strict per-pixel checks."""
    w, h = scene.render.resolution_x, scene.render.resolution_y
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    corners = np.zeros((h, w), dtype=bool)
    approximate = np.zeros((h, w), dtype=bool)
    for obj, edges in placements:
        m = obj.matrix_world
        p0 = ann.gltf_to_blender(edges.p0)
        p1 = ann.gltf_to_blender(edges.p1)
        # Corners: vertices where two or more filleted edges meet.
        ends = np.round(np.concatenate([p0, p1]) / max(edges.weld_tolerance, 1e-9)).astype(np.int64)
        _, inverse, counts = np.unique(ends, axis=0, return_inverse=True, return_counts=True)
        points = np.concatenate([p0, p1])
        seen = set()
        for i in np.nonzero(counts[inverse.ravel()] >= 2)[0]:
            key = int(inverse.ravel()[i])
            if key in seen:
                continue
            seen.add(key)
            wp = m @ Vector(points[i])
            x, y = project(scene, cam, wp)
            near = [k for k in range(len(edges)) if np.allclose(p0[k], points[i]) or np.allclose(p1[k], points[i])]
            reach_world = max(float(edges.tangent_offset[k]) for k in near) if near else 0.0
            reach = 2.0 + 2.0 * reach_world / pixel_footprint(scene, cam, wp)
            corners |= (xx - x) ** 2 + (yy - y) ** 2 <= reach ** 2
        for k in info["approximate"]:
            a, b = m @ Vector(p0[k]), m @ Vector(p1[k])
            (ax, ay), (bx, by) = project(scene, cam, a), project(scene, cam, b)
            reach = 2.0 + 2.0 * float(edges.tangent_offset[k]) / min(pixel_footprint(scene, cam, a), pixel_footprint(scene, cam, b))
            dx, dy = bx - ax, by - ay
            length2 = max(dx * dx + dy * dy, 1e-12)
            t = np.clip(((xx - ax) * dx + (yy - ay) * dy) / length2, 0.0, 1.0)
            approximate |= (xx - (ax + t * dx)) ** 2 + (yy - (ay + t * dy)) ** 2 <= reach ** 2
    return corners, approximate


def edge_id_map(scene, cam, placements, samples_per_edge=16):
    """The edge-id AOV of the bevelled scene: each pixel within a fillet's
    projected width (+1 px) of a visible stretch of annotated edge k gets
    id k + 1, numbered over the annotated meshes in file order; the nearest
    edge wins. Visibility is a ray from the camera to the middle of the
    fillet surface, at `samples_per_edge` points along each edge."""
    w, h = scene.render.resolution_x, scene.render.resolution_y
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    best = np.full((h, w), np.inf)
    ids = np.zeros((h, w), np.float32)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    origin = cam.matrix_world.translation
    first_id = {}
    next_id = 1
    for obj, edges in placements:
        if edges.mesh_index not in first_id:
            first_id[edges.mesh_index] = next_id
            next_id += len(edges)
    for obj, edges in placements:
        m = obj.matrix_world
        p0 = ann.gltf_to_blender(edges.p0)
        p1 = ann.gltf_to_blender(edges.p1)
        na = ann.gltf_to_blender(edges.normal_a)
        nb = ann.gltf_to_blender(edges.normal_b)
        for k in range(len(edges)):
            r = float(edges.radius[k])
            half = float(edges.angle[k]) / 2.0
            bis = na[k] + nb[k]
            bis = bis / max(np.linalg.norm(bis), 1e-12)
            # The middle of the fillet: r(1/cos(θ/2) − 1) inside a convex
            # sharp edge, as far outside a concave one.
            inset = r * (1.0 / math.cos(half) - 1.0)
            shift = (-bis * inset) if not edges.concave[k] else (bis * inset)
            ts = (np.arange(samples_per_edge) + 0.5) / samples_per_edge
            visible = []
            for t in ts:
                local = p0[k] + t * (p1[k] - p0[k]) + shift
                target = m @ Vector(local)
                direction = target - origin
                dist = direction.length
                hit, loc, *_ = scene.ray_cast(depsgraph, origin, direction.normalized(), distance=dist * (1 + 1e-6))
                visible.append((not hit) or (loc - origin).length >= dist - max(4.0 * r, 1e-5 * dist))
            for i, t in enumerate(ts):
                if not visible[i]:
                    continue
                t0, t1 = t - 0.5 / samples_per_edge, t + 0.5 / samples_per_edge
                a = m @ Vector(p0[k] + t0 * (p1[k] - p0[k]))
                b = m @ Vector(p0[k] + t1 * (p1[k] - p0[k]))
                (ax, ay), (bx, by) = project(scene, cam, a), project(scene, cam, b)
                reach = 1.0 + float(edges.tangent_offset[k]) / min(pixel_footprint(scene, cam, a), pixel_footprint(scene, cam, b))
                lo_x, hi_x = int(max(0, min(ax, bx) - reach - 1)), int(min(w, max(ax, bx) + reach + 2))
                lo_y, hi_y = int(max(0, min(ay, by) - reach - 1)), int(min(h, max(ay, by) + reach + 2))
                if lo_x >= hi_x or lo_y >= hi_y:
                    continue
                px, py = xx[lo_y:hi_y, lo_x:hi_x], yy[lo_y:hi_y, lo_x:hi_x]
                dx, dy = bx - ax, by - ay
                length2 = max(dx * dx + dy * dy, 1e-12)
                u = np.clip(((px - ax) * dx + (py - ay) * dy) / length2, 0.0, 1.0)
                d = np.hypot(px - (ax + u * dx), py - (ay + u * dy))
                window = best[lo_y:hi_y, lo_x:hi_x]
                take = (d <= reach) & (d < window)
                window[take] = d[take]
                ids[lo_y:hi_y, lo_x:hi_x][take] = first_id[edges.mesh_index] + k
    return ids


def write_id_exr(path, ids):
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(header, {"id": ids.astype(np.float32)}).write(path)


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
        render.render_to(scene, os.path.join(os.path.abspath(args.out), "face.exr"))
        record["times"]["face"] = time.perf_counter() - t

    # Bevel every annotated mesh.
    objects = fillets.find_mesh_objects(edges_by_mesh)
    placements, originals, slots, infos = [], {}, {}, []
    done = set()
    for edges in edges_by_mesh:
        for obj in objects.get(edges.mesh_index, []):
            placements.append((obj, edges))
            if obj.data.name in done:
                continue
            done.add(obj.data.name)
            originals[obj.name] = list(obj.data.materials)
            slots[obj.name] = render.add_fillet_slot(obj)
            info = fillets.apply_fillets(obj, edges, material_index=slots[obj.name])
            error, measured = fillets.measure_radius(obj, edges, slots[obj.name])
            info["radius_relative_error"] = error
            info["radius_edges_measured"] = measured
            info["edges"] = len(edges)
            infos.append(info)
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
    write_id_exr(os.path.join(args.out, "edge_ids.exr"), edge_id_map(scene, cam, placements))
    corners, approximate = masks(scene, cam, placements, infos[0] if len(infos) == 1 else {"approximate": []})
    write_gray_png(os.path.join(args.out, "mask_corners.png"), corners)
    write_gray_png(os.path.join(args.out, "mask_approximate.png"), approximate)
    record["masked_pixels"] = {"corners": int(corners.sum()), "approximate": int(approximate.sum())}
    with open(os.path.join(args.out, "reference.json"), "w") as f:
        json.dump(record, f, indent=2, sort_keys=True)
        f.write("\n")
    print("EDGEFLUX-JSON " + json.dumps(record))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
