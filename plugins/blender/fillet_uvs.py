"""Where the Bevel modifier puts the UVs of the fillets that reference.py
builds, against the edge pass's model: each fillet point takes the UV of
its projection onto the face of its side.

    PYTHON plugins/blender/fillet_uvs.py SCENE.glb

The scene is imported and bevelled as reference.py does it, which since
2026-12-25 gives every strip corner that projection itself
(fillets.project_strip_attributes): the Bevel modifier gives it to every
profile vertex but the middle one, which keeps the sharp corner's UV. The
check keeps its own projection and strip rule rather than the harness's
code, which it checks. Before the bevel, every triangle of every mesh is
kept with its plane and its UVs (the active UV map). After it, every face corner of a fillet polygon is
checked against the projections of its vertex onto the original triangles
within the largest fillet radius of it: it matches when one of them gives
its UV within 1e-5. Prints, per object and separately for the strips
(quads along an edge) and the corner patches (which keep the modifier's
UVs), the corners that match, and for the others how many lie nearest two
faces of different planes at once (a profile's middle vertex) and how far
off their UVs are. The last line, "EDGEFLUX-JSON {...}", has the counts per
object.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402,F401
import numpy as np  # noqa: E402

import reference  # noqa: E402
from edgeflux_blender import annotation as ann  # noqa: E402

MATCH = 1e-5


def triangles(mesh):
    """Each triangle's corners (3×3) and UVs (3×2), in object space."""
    uv = mesh.uv_layers.active.data
    corners = np.array([[mesh.vertices[mesh.loops[li].vertex_index].co[:] for li in t.loops]
                        for t in mesh.loop_triangles])
    uvs = np.array([[uv[li].uv[:] for li in t.loops] for t in mesh.loop_triangles])
    return corners, uvs


def projected_uvs(p, corners, uvs):
    """Plane distance of p from each triangle, and the UV of its projection
    (barycentric coordinates of the projection, so exact on a planar face
    whose UVs are affine)."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    n = np.cross(b - a, c - a)
    area2 = np.einsum("ij,ij->i", n, n)
    n_unit = n / np.sqrt(area2)[:, None]
    dist = np.abs(np.einsum("ij,ij->i", p - a, n_unit))
    q = p - np.einsum("ij,ij->i", p - a, n_unit)[:, None] * n_unit
    wa = np.einsum("ij,ij->i", np.cross(c - b, q - b), n) / area2
    wb = np.einsum("ij,ij->i", np.cross(a - c, q - c), n) / area2
    wc = 1.0 - wa - wb
    uv = wa[:, None] * uvs[:, 0] + wb[:, None] * uvs[:, 1] + wc[:, None] * uvs[:, 2]
    return dist, uv, np.stack([wa, wb, wc], 1)


def is_strip(pts, directions):
    """A fillet strip is a quad with two sides along its edge (within
    0.999 in cosine of one of the annotated edges' `directions`, unit
    rows), at least four times longer than the other two: the harness's
    rule (fillets.bake_exact_fillets), there with the edge the face belongs
    to. The rest of a fillet's faces are corner patches."""
    if len(pts) != 4:
        return False
    sides = np.roll(pts, -1, axis=0) - pts
    lengths = np.linalg.norm(sides, axis=1)
    order = np.argsort(lengths)
    if lengths[order[2]] < 4.0 * lengths[order[1]]:
        return False
    long_sides = sides[order[2:]] / lengths[order[2:], None]
    return bool((np.abs(long_sides @ directions.T) >= 0.999).any(axis=1).all())


def main(argv):
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    scene_path = argv[0]
    edges_by_mesh = ann.read_annotation(scene_path)
    reference.import_scene(scene_path)
    before = {}
    for obj in bpy.data.objects:
        if obj.type == "MESH" and obj.data.uv_layers:
            obj.data.calc_loop_triangles()
            before[obj.name] = triangles(obj.data)
    if not before:
        print(f"{scene_path}: no mesh has a UV map", file=sys.stderr)
        return 2
    r_max = max(float(e.radius.max()) for e in edges_by_mesh if len(e))
    directions = np.concatenate([ann.gltf_to_blender(e.p1) - ann.gltf_to_blender(e.p0) for e in edges_by_mesh])
    directions /= np.maximum(np.linalg.norm(directions, axis=1, keepdims=True), 1e-30)
    placements, _, slots, _ = reference.apply_all_fillets(edges_by_mesh)
    seen, report = set(), {}
    for obj, _ in placements:
        if obj.name in seen or obj.name not in before:
            continue
        seen.add(obj.name)
        corners, uvs = before[obj.name]
        plane_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        plane_normals /= np.linalg.norm(plane_normals, axis=1)[:, None]
        mesh, slot = obj.data, slots[obj.name]
        uv = mesh.uv_layers.active.data
        tally = {kind: {"matched": 0, "middle": 0, "other": 0, "off": []} for kind in ("strips", "patches")}
        for poly in mesh.polygons:
            if poly.material_index != slot:
                continue
            pts = np.array([mesh.vertices[mesh.loops[li].vertex_index].co[:] for li in poly.loop_indices])
            t = tally["strips" if is_strip(pts, directions) else "patches"]
            for li, p in zip(poly.loop_indices, pts):
                dist, proj, w = projected_uvs(p, corners, uvs)
                near = (dist <= 1.05 * r_max) & (w.min(1) >= -1e-3)
                if not near.any():
                    t["other"] += 1
                    continue
                miss = np.linalg.norm(proj[near] - np.array(uv[li].uv[:]), axis=1)
                if miss.min() <= MATCH:
                    t["matched"] += 1
                    continue
                t["off"].append(miss.min())
                # Two faces of different planes both nearest?
                d, normals = dist[near], plane_normals[near]
                nearest = normals[d <= d.min() + 1e-3 * r_max]
                if (np.abs(nearest @ nearest[0]) < 0.999).any():
                    t["middle"] += 1
                else:
                    t["other"] += 1
        report[obj.name] = {kind: {k: t[k] for k in ("matched", "middle", "other")} for kind, t in tally.items()}
        for kind, t in tally.items():
            total = t["matched"] + t["middle"] + t["other"]
            print(f"{obj.name}, {kind}: {total} fillet face corners; {t['matched']} take the UV of their "
                  f"projection onto a face; {t['middle']} others lie nearest two faces' planes at once "
                  f"(a profile's middle vertex), {t['other']} elsewhere")
            if t["off"]:
                off = np.array(t["off"])
                print(f"  UV off the nearest projection: min {off.min():.3g}, median "
                      f"{np.median(off):.3g}, max {off.max():.3g}")
    print("EDGEFLUX-JSON " + json.dumps(report, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
