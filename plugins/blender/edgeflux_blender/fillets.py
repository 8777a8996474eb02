"""Turn edgeflux annotations into real fillet geometry in Blender.

The mesh is welded by distance (Blender's importer only merges vertices
that share position and normal), each annotated edge gets a bevel weight,
and a Bevel modifier (OFFSET, profile 0.5, harden normals) rounds it. With
OFFSET the width is the distance from the sharp edge to each new tangent
edge, which for a fillet of radius r and turning angle θ is r·tan(θ/2). At
90° profile 0.5 gives an exact circular arc of radius r. At other angles the
modifier's profile is an ellipse, so those edges are reported as
approximate.
"""
import math

import bmesh
import bpy
import numpy as np
from mathutils import Vector, kdtree

from .annotation import gltf_to_blender

MODIFIER_NAME = "edgeflux fillets"
BEVEL_WEIGHT = "bevel_weight_edge"
#: Edges whose turning angle is within this of 90° get an exact circular
#: fillet from the Bevel modifier; the others are approximate.
EXACT_ANGLE_TOLERANCE = math.radians(0.5)


class FilletError(Exception):
    pass


def find_mesh_objects(edges_by_mesh):
    """Map each annotated glTF mesh to the Blender mesh objects that use it.

    The importer keeps mesh extras as custom properties of the mesh data,
    so a mesh is found by its edgeflux_v1 record (the accessor indices are
    unique within a file); the mesh name is the fallback."""
    out = {}
    for edges in edges_by_mesh:
        wanted = edges.record.get("accessors", {}).get("p0")
        found = []
        for obj in bpy.data.objects:
            if obj.type != "MESH":
                continue
            prop = obj.data.get("edgeflux_v1")
            if prop is not None:
                try:
                    same = int(prop["accessors"]["p0"]) == wanted if wanted is not None else int(prop["edge_count"]) == 0
                except (KeyError, TypeError):
                    same = False
                if same and obj.data.name.split(".")[0] == edges.name.split(".")[0]:
                    found.append(obj)
            elif obj.data.name == edges.name:
                found.append(obj)
        out[edges.mesh_index] = found
    return out


def segments_for(angles):
    """Enough segments that each spans at most π/64 of the normal sweep."""
    if len(angles) == 0:
        return 1
    n = int(min(64, max(4, math.ceil(float(np.max(angles)) / (math.pi / 64) - 1e-6))))
    return n + (n % 2)  # even: the corner patches are then exact sphere octants


#: Faces this close to coplanar are merged before bevelling (radians).
PLANAR_ANGLE = math.radians(0.01)


def weld(mesh, tolerance):
    """Merge by distance, then dissolve the diagonals of planar
    triangulations: a corner vertex with extra unbevelled edges gets a
    different corner patch from the Bevel modifier, not a sphere octant."""
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=tolerance)
    planar = [e for e in bm.edges if len(e.link_faces) == 2 and e.calc_face_angle(math.pi) < PLANAR_ANGLE]
    bmesh.ops.dissolve_edges(bm, edges=planar, use_verts=False, use_face_split=False)
    bm.to_mesh(mesh)
    bm.free()


def apply_fillets(obj, edges, material_index=-1, segments=None):
    """Weld `obj`'s mesh, weight its annotated edges and add the Bevel modifier.

    Returns a dict: matched and unmatched edge counts, the indices of
    approximate (non-90°) edges, the modifier's width and segments. Raises
    FilletError when an annotated edge is not found in the mesh."""
    mesh = obj.data
    # Blender's importer keeps the file's split normals and sharp flags; the
    # fillets need smooth shading with hardened normals instead.
    for name in ("custom_normal", "sharp_edge", "sharp_face"):
        if name in mesh.attributes:
            mesh.attributes.remove(mesh.attributes[name])
    weld(mesh, edges.weld_tolerance)
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bm.verts.ensure_lookup_table()
    tree = kdtree.KDTree(len(bm.verts))
    for v in bm.verts:
        tree.insert(v.co, v.index)
    tree.balance()
    layer = bm.edges.layers.float.get(BEVEL_WEIGHT) or bm.edges.layers.float.new(BEVEL_WEIGHT)
    for e in bm.edges:
        e[layer] = 0.0
    offsets = edges.tangent_offset.astype(np.float64)
    width = float(np.max(offsets)) if len(offsets) else 0.0
    # Weights rounded to 1e-6: fillets meant to be equal must be exactly
    # equal, or the modifier does not recognise a cube corner and builds a
    # different corner patch instead of a sphere octant.
    weights = np.round(offsets / width, 6) if width > 0 else np.zeros(len(offsets))
    p0 = gltf_to_blender(edges.p0)
    p1 = gltf_to_blender(edges.p1)
    reach = max(10.0 * edges.weld_tolerance, 1e-7)
    unmatched = []
    for k in range(len(edges)):
        (c0, i0, d0), (c1, i1, d1) = tree.find(Vector(p0[k])), tree.find(Vector(p1[k]))
        edge = bm.edges.get((bm.verts[i0], bm.verts[i1])) if d0 <= reach and d1 <= reach else None
        if edge is None:
            unmatched.append(k)
            continue
        edge[layer] = weights[k]
    bm.to_mesh(mesh)
    bm.free()
    if unmatched:
        raise FilletError(f"{obj.name}: {len(unmatched)} annotated edges not found in the mesh (first: {unmatched[:5]})")
    mesh.shade_smooth()
    segments = segments or segments_for(edges.angle)
    mod = obj.modifiers.get(MODIFIER_NAME) or obj.modifiers.new(MODIFIER_NAME, "BEVEL")
    mod.affect = "EDGES"
    mod.offset_type = "OFFSET"
    mod.width = width
    mod.segments = segments
    mod.profile = 0.5
    mod.limit_method = "WEIGHT"
    mod.harden_normals = True
    mod.use_clamp_overlap = False
    mod.material = material_index
    approximate = [int(k) for k in np.nonzero(np.abs(edges.angle - math.pi / 2) > EXACT_ANGLE_TOLERANCE)[0]]
    return {
        "object": obj.name,
        "matched": len(edges) - len(unmatched),
        "unmatched": len(unmatched),
        "approximate": approximate,
        "width": width,
        "segments": segments,
    }


def measure_radius(obj, edges, material_index):
    """Measure the fillets the modifier made. For each exact (90°) edge, cut
    the fillet faces (material `material_index`) with the plane through the
    edge's midpoint, perpendicular to it: the cut points near the edge must
    lie at the annotated radius from the fillet's axis. Returns (largest
    relative error, number of edges measured)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph).to_mesh()
    verts = np.array([v.co[:] for v in evaluated.vertices], dtype=np.float64)
    fillet_edges = set()
    for poly in evaluated.polygons:
        if poly.material_index == material_index:
            fillet_edges.update(poly.edge_keys)
    obj.evaluated_get(depsgraph).to_mesh_clear()
    if not fillet_edges:
        return float("inf"), 0
    pairs = np.array(sorted(fillet_edges), dtype=np.int64)
    a, b = verts[pairs[:, 0]], verts[pairs[:, 1]]
    exact = np.abs(edges.angle - math.pi / 2) <= EXACT_ANGLE_TOLERANCE
    p0 = gltf_to_blender(edges.p0)
    p1 = gltf_to_blender(edges.p1)
    na = gltf_to_blender(edges.normal_a)
    nb = gltf_to_blender(edges.normal_b)
    worst, measured = 0.0, 0
    for k in np.nonzero(exact)[0]:
        r = float(edges.radius[k])
        if r <= 0:
            continue
        t = p1[k] - p0[k]
        t /= np.linalg.norm(t)
        mid = 0.5 * (p0[k] + p1[k])
        bis = na[k] + nb[k]
        bis /= np.linalg.norm(bis)
        half = float(edges.angle[k]) / 2
        sign = 1.0 if edges.concave[k] else -1.0
        axis = mid + sign * bis * r / math.cos(half)
        da, db = (a - mid) @ t, (b - mid) @ t
        crossing = (da * db < 0) & (np.abs(da - db) > 0)
        u = da[crossing] / (da[crossing] - db[crossing])
        cut = a[crossing] + (b[crossing] - a[crossing]) * u[:, None]
        near = np.linalg.norm(cut - mid, axis=1) <= 2.0 * r / math.cos(half)
        if not near.any():
            continue
        radial = np.linalg.norm(cut[near] - axis, axis=1)
        worst = max(worst, float(np.max(np.abs(radial - r)) / r))
        measured += 1
    return worst, measured
