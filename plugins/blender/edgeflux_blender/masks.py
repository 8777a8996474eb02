"""The images that go with a reference render: which pixels strict checks
leave out, and which fillet each pixel belongs to.

- mask_corners.png: pixels around projected corners (three or more filleted
  edges, or two that turn sharply), where Cycles cannot converge the corner
  glints;
- mask_approximate.png: pixels along fillets the Bevel modifier only
  approximates (non-90° edges);
- edge_ids.exr (channel id): each visible fillet's pixels, numbered k + 1 for
  annotated edge k of the file (counting over the annotated meshes in order).

They need only the scene, its annotation and the camera, not a render, so
they are a separate stage: fixing them does not make the renders stale.
"""
import math

import bpy
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from . import annotation as ann
from .png import write_gray_png

#: Two filleted edges meeting at a vertex make a corner when they turn by
#: more than this.
CORNER_TURN = math.radians(30.0)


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


def masks(scene, cam, placements, approximate_by_mesh):
    """Masks of pixels to leave out of strict per-pixel checks: around
    projected corners, and along approximate (non-90°) fillets, whose edge
    indices `approximate_by_mesh` lists per annotated mesh index."""
    w, h = scene.render.resolution_x, scene.render.resolution_y
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    corners = np.zeros((h, w), dtype=bool)
    approximate = np.zeros((h, w), dtype=bool)
    for obj, edges in placements:
        m = obj.matrix_world
        p0 = ann.gltf_to_blender(edges.p0)
        p1 = ann.gltf_to_blender(edges.p1)
        # Corners: vertices where three or more filleted edges meet, or two
        # that turn by more than CORNER_TURN (a polyline rim, such as a
        # round hole's, turns gently at every vertex and is no corner).
        points = np.concatenate([p0, p1])
        ends = np.round(points / max(edges.weld_tolerance, 1e-9)).astype(np.int64)
        _, inverse = np.unique(ends, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        n = len(edges)
        directions = (p1 - p0) / np.maximum(np.linalg.norm(p1 - p0, axis=1, keepdims=True), 1e-30)
        for key in np.unique(inverse):
            members = np.nonzero(inverse == key)[0]
            incident = [int(i % n) for i in members]
            if len(incident) < 2:
                continue
            if len(incident) == 2:
                cos_turn = abs(float(directions[incident[0]] @ directions[incident[1]]))
                if cos_turn >= math.cos(CORNER_TURN):
                    continue
            wp = m @ Vector(points[members[0]])
            x, y = project(scene, cam, wp)
            reach_world = max(float(edges.tangent_offset[k]) for k in incident)
            reach = 2.0 + 2.0 * reach_world / pixel_footprint(scene, cam, wp)
            corners |= (xx - x) ** 2 + (yy - y) ** 2 <= reach ** 2
        for k in approximate_by_mesh.get(edges.mesh_index, []):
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


def write_all(scene, cam, placements, approximate_by_mesh, out):
    """Write the masks and the edge-id map into `out`; returns pixel counts."""
    import os

    corners, approximate = masks(scene, cam, placements, approximate_by_mesh)
    write_gray_png(os.path.join(out, "mask_corners.png"), corners)
    write_gray_png(os.path.join(out, "mask_approximate.png"), approximate)
    write_id_exr(os.path.join(out, "edge_ids.exr"), edge_id_map(scene, cam, placements))
    return {"corners": int(corners.sum()), "approximate": int(approximate.sum())}
