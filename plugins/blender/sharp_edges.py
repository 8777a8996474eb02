"""What Blender itself calls sharp, for comparison with `edgeflux inspect`.

For each glTF/GLB given: import it with Blender's own glTF importer, merge
vertices by distance (per mesh, with the tolerance given or edgeflux's
default of 1e-5 times the mesh's bounding-box diagonal), then run
`bpy.ops.mesh.edges_select_sharp` at the angle given and count the selected
edges, splitting them into convex and concave with BMesh. Prints one JSON
object with the totals over all meshes. Run with a Python that has bpy:

    PYTHON plugins/blender/sharp_edges.py FILE [--angle 30] [--weld TOL]
"""
import argparse
import json
import math
import sys

import bpy  # noqa: E402  (bpy first: it makes bmesh and mathutils importable)
import bmesh  # noqa: E402
from mathutils import Vector  # noqa: E402


def count(path, angle_deg, weld):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    totals = {"convex": 0, "concave": 0, "sharp": 0, "meshes": 0}
    seen = set()
    for obj in list(bpy.context.scene.objects):
        if obj.type != "MESH" or obj.data.name in seen:
            continue
        seen.add(obj.data.name)
        totals["meshes"] += 1
        mesh = obj.data
        corners = [Vector(v.co) for v in mesh.vertices]
        lo = Vector([min(c[i] for c in corners) for i in range(3)])
        hi = Vector([max(c[i] for c in corners) for i in range(3)])
        tol = weld if weld is not None else 1e-5 * (hi - lo).length
        bpy.context.view_layer.objects.active = obj
        for o in bpy.context.scene.objects:
            o.select_set(o == obj)
        bpy.ops.object.mode_set(mode="EDIT")
        bm = bmesh.from_edit_mesh(mesh)
        bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=tol)
        bmesh.update_edit_mesh(mesh)
        bpy.ops.mesh.select_mode(type="EDGE")
        bpy.ops.mesh.select_all(action="DESELECT")
        bpy.ops.mesh.edges_select_sharp(sharpness=math.radians(angle_deg))
        bm = bmesh.from_edit_mesh(mesh)
        for e in bm.edges:
            if e.select:
                totals["sharp"] += 1
                if e.is_convex:
                    totals["convex"] += 1
                else:
                    totals["concave"] += 1
        bpy.ops.object.mode_set(mode="OBJECT")
    return totals


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--angle", type=float, default=30.0)
    ap.add_argument("--weld", type=float, default=None)
    args = ap.parse_args()
    result = {f: count(f, args.angle, args.weld) for f in args.files}
    sys.stdout.write("EDGEFLUX-JSON " + json.dumps(result) + "\n")


if __name__ == "__main__":
    main()
