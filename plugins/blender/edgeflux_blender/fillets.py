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


#: The file's normals at the two faces of an edge that differ by more
#: than this at either end split there: a crease, shaded flat on each side
#: (edgeflux's rule for smooth-shaded edges, `edges::detect_shaded`).
SPLIT_NORMAL_ANGLE = math.radians(1.0)


def corner_normals_and_positions(mesh):
    """The imported mesh's corner (loop) normals, each corner's vertex index
    and the vertex positions, as arrays (L, 3), (L,) and (V, 3)."""
    n_loops = len(mesh.loops)
    corner = np.zeros(n_loops * 3)
    mesh.corner_normals.foreach_get("vector", corner)
    vert_index = np.zeros(n_loops, np.int64)
    mesh.loops.foreach_get("vertex_index", vert_index)
    co = np.zeros(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    return corner.reshape(-1, 3), vert_index, co.reshape(-1, 3)


def split_normal_sides(mesh):
    """Each face side of the imported mesh with the file's normals at its two
    corners: a list of (position a, position b, normal at a, normal at b).
    Read before the file's normals are removed; `mark_split_seams` finds,
    after the weld, the edges whose two sides disagree."""
    corner, vert_index, co = corner_normals_and_positions(mesh)
    sides = []
    for poly in mesh.polygons:
        loops = list(range(poly.loop_start, poly.loop_start + poly.loop_total))
        for i, la in enumerate(loops):
            lb = loops[(i + 1) % len(loops)]
            sides.append((co[vert_index[la]], co[vert_index[lb]], corner[la], corner[lb]))
    return sides


def mark_split_seams(mesh, sides, tree, reach, annotated):
    """Mark sharp the welded mesh's edges, other than the annotated ones
    (`annotated`, vertex-index pairs), where the file's normals split: its
    two face sides carry normals more than SPLIT_NORMAL_ANGLE apart at
    either end. A faceted surface in the file (flat-shaded seams under the
    feature angle, not filleted) then stays faceted under the smooth
    shading the fillets need, as edgeflux's renderer shades it from the
    file's normals. Returns how many edges were marked."""
    at = {}
    for a, b, na, nb in sides:
        (_, ia, da), (_, ib, db) = tree.find(Vector(a)), tree.find(Vector(b))
        if da > reach or db > reach or ia == ib:
            continue
        ends = {ia: na, ib: nb}
        at.setdefault((min(ia, ib), max(ia, ib)), []).append(ends)
    cos_limit = math.cos(SPLIT_NORMAL_ANGLE)
    sharp = np.zeros(len(mesh.edges), bool)
    for e in mesh.edges:
        key = (min(e.vertices[0], e.vertices[1]), max(e.vertices[0], e.vertices[1]))
        found = at.get(key, [])
        if key in annotated or len(found) != 2:
            continue
        for v in key:
            n0, n1 = found[0][v], found[1][v]
            cos = float(n0 @ n1) / max(float(np.linalg.norm(n0) * np.linalg.norm(n1)), 1e-30)
            if cos < cos_limit:
                sharp[e.index] = True
    if sharp.any():
        attr = mesh.attributes.get("sharp_edge") or mesh.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
        attr.data.foreach_set("value", sharp)
    return int(sharp.sum())


def float_colours(mesh):
    """Make every byte colour attribute a float one of the same (decoded,
    linear) values. The Bevel modifier interpolates a BYTE_COLOR
    attribute's sRGB bytes for the corners it adds, which is darker than
    the linear blend Cycles makes across a face: on coloured_metal the
    bevelled faces' inset corners came out 1.2% darker on average (up to
    1.9%) than the file's colours at their positions, and the full
    reference's faces 0.7 to 1.1% darker than the face reference's. Float
    colours are interpolated linearly, as UVs are; the file's own corners
    keep their values. Returns how many attributes were converted."""
    attrs = list(mesh.color_attributes)
    if not any(a.data_type == "BYTE_COLOR" for a in attrs):
        return 0
    render_index = mesh.color_attributes.render_color_index
    converted = 0
    for attr in attrs:
        name, domain, kind = attr.name, attr.domain, attr.data_type
        values = np.zeros(len(attr.data) * 4, np.float32)
        attr.data.foreach_get("color", values)
        mesh.color_attributes.remove(attr)
        new = mesh.color_attributes.new(name, "FLOAT_COLOR" if kind == "BYTE_COLOR" else kind, domain)
        new.data.foreach_set("color", values)
        converted += kind == "BYTE_COLOR"
    mesh.color_attributes.render_color_index = render_index
    return converted


def apply_fillets(obj, edges, material_index=-1, segments=None):
    """Weld `obj`'s mesh, weight its annotated edges and add the Bevel modifier.

    Returns a dict: matched and unmatched edge counts, the indices of
    approximate (non-90°) edges, the modifier's width and segments. Raises
    FilletError when an annotated edge is not found in the mesh."""
    mesh = obj.data
    # Blender's importer keeps the file's split normals and sharp flags; the
    # fillets need smooth shading with hardened normals instead, and the
    # file's other creases are marked sharp again after the weld.
    float_colours(mesh)
    sides = split_normal_sides(mesh)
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
    annotated = set()
    for k in range(len(edges)):
        (c0, i0, d0), (c1, i1, d1) = tree.find(Vector(p0[k])), tree.find(Vector(p1[k]))
        edge = bm.edges.get((bm.verts[i0], bm.verts[i1])) if d0 <= reach and d1 <= reach else None
        if edge is None:
            unmatched.append(k)
            continue
        edge[layer] = weights[k]
        annotated.add((min(i0, i1), max(i0, i1)))
    bm.to_mesh(mesh)
    bm.free()
    if unmatched:
        raise FilletError(f"{obj.name}: {len(unmatched)} annotated edges not found in the mesh (first: {unmatched[:5]})")
    mesh.shade_smooth()
    creases = mark_split_seams(mesh, sides, tree, reach, annotated)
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
        "creases_kept": creases,
    }


#: How far past its tangent points (in angle about the axis) a cut point
#: still counts as a fillet's own in `measure_radius`.
WEDGE_SLACK = math.radians(2.0)


def measure_radius(obj, edges, material_index, all_edges=False):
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
    if all_edges:
        exact = np.ones(len(edges), bool)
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
        # Only this fillet's own cut: near the midpoint, and within its
        # wedge, the directions from the axis that lie between its two
        # tangent points (within WEDGE_SLACK). A neighbouring fillet's cut
        # can come as near the midpoint where fillets lie close together
        # (a gear's tooth roots), but it lies beyond a tangent point.
        near = np.linalg.norm(cut - mid, axis=1) <= 2.0 * r / math.cos(half)
        from_axis = cut - axis
        radial = np.linalg.norm(from_axis, axis=1)
        towards = (from_axis @ (-sign * bis)) / np.maximum(radial, 1e-300)
        own = near & (towards >= math.cos(half + WEDGE_SLACK))
        if not own.any():
            continue
        worst = max(worst, float(np.max(np.abs(radial[own] - r)) / r))
        measured += 1
    return worst, measured


def shading_normals(mesh, edges):
    """The file's shading normals beside each annotated edge, read from the
    imported mesh before `apply_fillets` replaces its normals: an array
    (E, 2, 2, 3) of [[n_A, n_B] at P0, [n_A, n_B] at P1] in mesh space.

    At each endpoint, for each side, the corner normal of the face there
    whose plane is closest to that side's face (whichever way either is
    wound), turned to agree with the annotated normal; a side with no such
    corner keeps its flat face normal. This is what edgeflux's renderer
    reads (`WorldEdge::shading`): beside a smooth-shaded face (a turned
    part's side) the normals change along the edge."""
    corner, vert_index, co = corner_normals_and_positions(mesh)
    n_loops = len(vert_index)
    poly_normal = np.zeros(len(mesh.polygons) * 3)
    mesh.polygons.foreach_get("normal", poly_normal)
    poly_normal = poly_normal.reshape(-1, 3)
    loop_poly = np.zeros(n_loops, np.int64)
    for poly in mesh.polygons:
        loop_poly[poly.loop_start:poly.loop_start + poly.loop_total] = poly.index
    tree = kdtree.KDTree(len(co))
    for i, p in enumerate(co):
        tree.insert(Vector(p), i)
    tree.balance()
    loops_of_vertex = {}
    for loop, v in enumerate(vert_index):
        loops_of_vertex.setdefault(int(v), []).append(loop)
    reach = max(10.0 * edges.weld_tolerance, 1e-7)
    ends = (gltf_to_blender(edges.p0), gltf_to_blender(edges.p1))
    sides = (gltf_to_blender(edges.normal_a), gltf_to_blender(edges.normal_b))
    out = np.zeros((len(edges), 2, 2, 3))
    for k in range(len(edges)):
        for end in range(2):
            near = [loop for _, v, _ in tree.find_range(Vector(ends[end][k]), reach)
                    for loop in loops_of_vertex.get(v, [])]
            for side in range(2):
                flat = sides[side][k]
                out[k, end, side] = flat
                if near:
                    facing = [abs(float(poly_normal[loop_poly[loop]] @ flat)) for loop in near]
                    best = near[int(np.argmax(facing))]
                    if max(facing) > 0.99:
                        n = corner[best] / max(np.linalg.norm(corner[best]), 1e-12)
                        out[k, end, side] = n if n @ flat >= 0.0 else -n
    return out


def surface_attributes(mesh):
    """The imported mesh's triangles with the surface attributes of their
    corners, read before `apply_fillets` welds and bevels it: a dict with
    "corners" (T, 3, 3) positions, "normals" (T, 3) unit plane normals
    and "values", {(kind, name): (T, 3, width)} for every UV map ("uv")
    and every face-corner or vertex colour attribute ("colour"), the
    colours as linear floats. `project_strip_attributes` gives the fillet
    strips these values from them."""
    mesh.calc_loop_triangles()
    n_tris = len(mesh.loop_triangles)
    loops = np.zeros(n_tris * 3, np.int64)
    mesh.loop_triangles.foreach_get("loops", loops)
    loops = loops.reshape(-1, 3)
    _, vert_index, co = corner_normals_and_positions(mesh)
    corners = co[vert_index[loops]]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    values = {}
    for uv in mesh.uv_layers:
        data = np.zeros(len(uv.data) * 2)
        uv.data.foreach_get("uv", data)
        values[("uv", uv.name)] = data.reshape(-1, 2)[loops]
    for attr in mesh.color_attributes:
        data = np.zeros(len(attr.data) * 4)
        attr.data.foreach_get("color", data)
        data = data.reshape(-1, 4)
        values[("colour", attr.name)] = data[loops] if attr.domain == "CORNER" else data[vert_index[loops]]
    return {"corners": corners, "normals": normals, "values": values}


def _side_faces(surface, edges, reach):
    """For each annotated edge and side, the original triangles of that
    side's face near the edge: first the side's own triangle (one with
    corners at both of the edge's ends, its plane nearest the side's
    annotated normal, whichever way it is wound), then the others in its
    plane with a corner at either end (normals within 1e-6 in cosine,
    corners within 1e-6 of the mesh's size of the plane): a strip's corners
    lie within a fillet's width of an end. A list of index arrays per edge
    and side, empty where no triangle has both ends."""
    corners, normals = surface["corners"], surface["normals"]
    flat = corners.reshape(-1, 3)
    extent = float(np.ptp(flat, axis=0).max()) if len(flat) else 1.0
    tree = kdtree.KDTree(len(flat))
    for i, p in enumerate(flat):
        tree.insert(Vector(p), i)
    tree.balance()
    ends = (gltf_to_blender(edges.p0), gltf_to_blender(edges.p1))
    sides = (gltf_to_blender(edges.normal_a), gltf_to_blender(edges.normal_b))
    out = []
    for k in range(len(edges)):
        at = [{i // 3 for _, i, _ in tree.find_range(Vector(end[k]), reach)} for end in ends]
        both = np.array(sorted(at[0] & at[1]), np.int64)
        either = np.array(sorted(at[0] | at[1]), np.int64)
        per_side = []
        for side in range(2):
            if len(both) == 0:
                per_side.append(np.zeros(0, np.int64))
                continue
            own = both[int(np.argmax(np.abs(normals[both] @ sides[side][k])))]
            n, a = normals[own], corners[own, 0]
            off = np.abs((corners[either] - a) @ n).max(axis=1)
            same = either[(normals[either] @ n > 1.0 - 1e-6) & (off <= 1e-6 * extent) & (either != own)]
            per_side.append(np.concatenate([[own], same]))
        out.append(per_side)
    return out


def _barycentric(q, a, b, c):
    """Barycentric coordinates (rows) of points q projected onto the plane
    of triangle (a, b, c)."""
    n = np.cross(b - a, c - a)
    area2 = float(n @ n)
    q = q - ((q - a) @ n / area2)[:, None] * n
    wa = np.cross(c - b, q - b) @ n / area2
    wb = np.cross(a - c, q - c) @ n / area2
    return np.stack([wa, wb, 1.0 - wa - wb], 1)


def project_strip_attributes(mesh, strips, edges, surface):
    """Give every corner of every fillet strip the UVs and colours of its
    projection onto the original face of its side: those of the triangle
    of that face that the projection falls in (the side's triangle, or one
    in its plane at either end of the edge, `_side_faces`), extrapolated
    from the side's triangle where it falls in none.

    The Bevel modifier does this for every profile vertex but the middle
    one, which keeps the sharp corner's values (measured with
    plugins/blender/fillet_uvs.py): over the middle 1/segments of the sweep
    the fillet's texture then bends towards the crease, which a continuous
    fillet does not do. `strips` lists (loops, edge, side), side 0 or 1
    being the face the strip lies nearer. Corner patches keep the
    modifier's values. Returns how many corners were set."""
    if not surface["values"] or not strips:
        return 0
    faces = _side_faces(surface, edges, max(10.0 * edges.weld_tolerance, 1e-7))
    tri_corners = surface["corners"]
    vert_index = np.zeros(len(mesh.loops), np.int64)
    mesh.loops.foreach_get("vertex_index", vert_index)
    co = np.zeros(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    targets = []
    for (kind, name), tri_values in surface["values"].items():
        if kind == "uv":
            layer = mesh.uv_layers.get(name)
            prop, width, domain = "uv", 2, "CORNER"
        else:
            layer = mesh.color_attributes.get(name)
            prop, width, domain = "color", 4, getattr(layer, "domain", None)
        if layer is None or domain != "CORNER":
            continue  # a vertex colour cannot differ between the two sides
        data = np.zeros(len(layer.data) * width)
        layer.data.foreach_get(prop, data)
        targets.append((layer, prop, data.reshape(-1, width), tri_values))
    count = 0
    for loops, k, side in strips:
        candidates = faces[k][side]
        if len(candidates) == 0:
            continue
        tri = candidates[0]
        q = co[vert_index[loops]]
        own = _barycentric(q, *tri_corners[tri])
        best_tri = np.full(len(q), tri)
        best_w, best_min = own, own.min(axis=1)
        for other in candidates[1:]:
            w = _barycentric(q, *tri_corners[other])
            inside = w.min(axis=1)
            better = inside > np.maximum(best_min, -1e-9)
            best_tri[better], best_w[better], best_min[better] = other, w[better], inside[better]
        for _, _, data, tri_values in targets:
            data[loops] = np.einsum("ij,ijk->ik", best_w, tri_values[best_tri])
        count += len(loops)
    for layer, prop, data, _ in targets:
        layer.data.foreach_set(prop, data.ravel())
    return count


def _winding_normal(points):
    """The normal of a polygon (rows, in order) along its winding: Newell's
    sum of the cross products of consecutive corners."""
    return np.sum(np.cross(points, np.roll(points, -1, axis=0)), axis=0)


def _slerp_sweep(n_a, n_b, u):
    """The unit normal a fraction u of the way from n_a to n_b on their great
    circle (rows), as the renderer's shading sweep."""
    w = n_b - np.sum(n_b * n_a, axis=1, keepdims=True) * n_a
    w /= np.maximum(np.linalg.norm(w, axis=1, keepdims=True), 1e-12)
    theta = np.arctan2(np.sum(n_b * w, axis=1), np.sum(n_b * n_a, axis=1))
    a = (u * theta)[:, None]
    return np.cos(a) * n_a + np.sin(a) * w


def bake_exact_fillets(obj, edges, shading, material_index, surface=None):
    """Apply the Bevel modifier and make every fillet an exact circular arc
    with exact normals.

    Positions: the modifier's profile is a circle only at 90° (an ellipse
    at other turning angles), so each vertex of a fillet strip is moved
    radially onto the cylinder of radius r about the fillet's axis. The
    tangent lines are already on it, so the strip stays attached to its
    faces; a vertex claimed by strips of two edges is left alone.

    Normals: the modifier's hardened normals are exact only for a fillet
    between two flat faces; beside a smooth-shaded face they are blended
    with that face's neighbours, so the highlight of a turned part's rim
    lands in the wrong place. Here every corner of a fillet face gets the
    normal of the ideal fillet at its position: with t the position along
    the edge and u the fraction of the turn (from the corner's direction
    about the fillet's axis), the normal u of the way from n_A(t) to n_B(t),
    the shading normals interpolated along the edge (as edgeflux's renderer
    sweeps them). Between flat faces this is the cylinder's own normal.
    A fillet face is a strip when it is a quad with two sides along its
    edge, at least four times longer than the other two; corner patches (the
    rest) get the normal about the end of the axis where the edge's strips
    end (the sphere's centre at a cube corner). Other faces keep the
    modifier's normals.

    UVs and colours: with `surface` (`surface_attributes` of the mesh as
    imported), every strip corner takes those of its projection onto the
    face of its side (`project_strip_attributes`).

    Returns (fillet corners given normals, strip vertices moved onto the
    arc, largest move as a fraction of r, strip corners given the UVs and
    colours of their projections)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    baked = bpy.data.meshes.new_from_object(evaluated, preserve_all_data_layers=True, depsgraph=depsgraph)
    old = obj.data
    # Every object that shares the mesh gets the baked one.
    for user in [o for o in bpy.data.objects if o.data == old]:
        m = user.modifiers.get(MODIFIER_NAME)
        if m is not None:
            user.modifiers.remove(m)
    old.user_remap(baked)
    mesh = baked
    n_loops = len(mesh.loops)
    normals = np.zeros(n_loops * 3)
    mesh.corner_normals.foreach_get("vector", normals)
    normals = normals.reshape(-1, 3)
    vert_index = np.zeros(n_loops, np.int64)
    mesh.loops.foreach_get("vertex_index", vert_index)
    co = np.zeros(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)

    p0 = gltf_to_blender(edges.p0)
    p1 = gltf_to_blender(edges.p1)
    na = gltf_to_blender(edges.normal_a)
    nb = gltf_to_blender(edges.normal_b)
    r = edges.radius.astype(np.float64)
    half = edges.angle.astype(np.float64) / 2.0
    concave = edges.concave
    length = np.linalg.norm(p1 - p0, axis=1)
    d = (p1 - p0) / np.maximum(length, 1e-30)[:, None]
    bis = na + nb
    bis /= np.maximum(np.linalg.norm(bis, axis=1, keepdims=True), 1e-12)
    sign = np.where(concave, 1.0, -1.0)
    offset = (sign * r / np.cos(half))[:, None] * bis  # sharp edge → fillet axis
    a0, a1 = p0 + offset, p1 + offset
    # Points along every fillet axis, at most `spacing` apart, in one tree:
    # a fillet face's centre lies within r / cos(half) of its own axis (a
    # strip's chord is inside the arc; a corner patch is beyond the axis's
    # end by at most that), so within that plus half a spacing of one of
    # its axis's points. Searching about the edges' centres instead needs a
    # radius of the longest edge's half length, and on an irregular mesh
    # every face then meets every edge.
    centres32 = (0.5 * (a0 + a1)).astype(np.float32)
    reach = r / np.cos(half)
    spacing = np.maximum(reach, length / 64.0)
    steps = np.ceil(length / np.maximum(spacing, 1e-30)).astype(np.int64)
    tree = kdtree.KDTree(int(np.sum(steps + 1)))
    for k in range(len(edges)):
        for t in np.linspace(0.0, 1.0, int(steps[k]) + 1):
            tree.insert(Vector(a0[k] + t * (a1[k] - a0[k])), k)
    tree.balance()
    search = float(np.max(reach + 0.5 * length / np.maximum(steps, 1))) * 1.001 if len(edges) else 0.0

    def along_and_distance(k, points, span=(0.0, 1.0)):
        t = (points - a0[k]) @ d[k] / max(length[k], 1e-30)
        tc = np.clip(t, span[0], span[1])
        radial = points - (a0[k] + tc[:, None] * (a1[k] - a0[k]))
        return t, radial

    def is_strip(k, pts):
        """A strip of edge k is a quad with two sides along the edge, much
        longer than its two sides across it; a corner patch has neither."""
        if len(pts) != 4:
            return False
        sides = np.roll(pts, -1, axis=0) - pts
        lengths = np.linalg.norm(sides, axis=1)
        along = np.abs(sides @ d[k]) >= 0.999 * np.maximum(lengths, 1e-30)
        if along.sum() != 2:
            return False
        return float(np.min(lengths[along])) >= 4.0 * float(np.max(lengths[~along]))

    # Which fillet each fillet face belongs to, and whether it is a strip
    # (along the edge) or a corner patch.
    owner = []
    for poly in mesh.polygons:
        if poly.material_index != material_index:
            continue
        loops = np.arange(poly.loop_start, poly.loop_start + poly.loop_total)
        pts = co[vert_index[loops]]
        centre = pts.mean(axis=0)
        # The fillet this face belongs to: its axis is at distance r from
        # the face's corners.
        best, best_err = None, np.inf
        # Candidates by distance from the face's centre to their edge's
        # centre, the order a search about the centres gave: where two
        # fit equally well (a patch at a cube's corner) the nearer wins.
        near = {k for _, k, _ in tree.find_range(Vector(centre), search)}
        for k in sorted(near, key=lambda k: (float(np.sum((centres32[k] - centre.astype(np.float32)) ** 2)), k)):
            t, radial = along_and_distance(k, pts)
            err = np.max(np.abs(np.linalg.norm(radial, axis=1) - r[k])) / r[k]
            tc = float(np.mean(t))
            err += 0.0 if 0.0 < tc < 1.0 else 1.0  # a strip of this edge wins over a corner
            if err < best_err:
                best, best_err = k, err
        if best is None:
            continue
        owner.append((loops, best, is_strip(best, pts)))

    # Each edge's strips span t in `span[k]`; past it lie the corner patches,
    # whose normals are taken about the axis's end there.
    span = {}
    for loops, k, strip in owner:
        if strip:
            t, _ = along_and_distance(k, co[vert_index[loops]])
            lo, hi = span.get(k, (np.inf, -np.inf))
            span[k] = (min(lo, float(t.min())), max(hi, float(t.max())))

    # Strip vertices onto the exact arc.
    claimed = {}
    for loops, k, strip in owner:
        if strip:
            for v in vert_index[loops]:
                claimed.setdefault(int(v), set()).add(k)
    moved, worst = 0, 0.0
    for v, ks in claimed.items():
        if len(ks) != 1:
            continue
        k = next(iter(ks))
        _, radial = along_and_distance(k, co[v:v + 1], span[k])
        dist = float(np.linalg.norm(radial))
        if dist <= 0.0:
            continue
        target = co[v] - radial[0] + radial[0] * (r[k] / dist)
        worst = max(worst, abs(dist - r[k]) / r[k])
        co[v] = target
        moved += 1
    mesh.vertices.foreach_set("co", co.ravel())
    mesh.update()

    set_count = 0
    strip_sides = []
    for loops, k, strip in owner:
        pts = co[vert_index[loops]]
        t, radial = along_and_distance(k, pts, span.get(k, (0.0, 1.0)))
        g = radial / np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-30)
        if concave[k]:
            g = -g
        if strip:
            # A strip: the ideal fillet's shading normal at (t, u).
            w = nb[k] - (nb[k] @ na[k]) * na[k]
            w /= max(np.linalg.norm(w), 1e-12)
            u = np.clip(np.arctan2(g @ w, g @ na[k]) / (2.0 * half[k]), 0.0, 1.0)
            tc = np.clip(t, 0.0, 1.0)[:, None]
            sa = (1.0 - tc) * shading[k, 0, 0] + tc * shading[k, 1, 0]
            sb = (1.0 - tc) * shading[k, 0, 1] + tc * shading[k, 1, 1]
            sa /= np.maximum(np.linalg.norm(sa, axis=1, keepdims=True), 1e-12)
            sb /= np.maximum(np.linalg.norm(sb, axis=1, keepdims=True), 1e-12)
            normals[loops] = _slerp_sweep(sa, sb, u)
            # The face the strip lies nearer: a profile of an even number of
            # segments has a vertex at u = 1/2, which each side's strips
            # then take as their own.
            strip_sides.append((loops, k, int(float(np.mean(u)) > 0.5)))
        else:
            normals[loops] = g
        # Cycles turns a face's shading normal with its geometric one when a
        # ray meets its back, so the normals must agree with the face's
        # winding: an inside-out solid's strips (the annotation's normals
        # point out of the solid, its winding into it) take them reversed,
        # as edgeflux's renderer turns the shading normals to its faces.
        normals[loops] *= np.where(normals[loops] @ _winding_normal(pts) < 0.0, -1.0, 1.0)[:, None]
        set_count += len(loops)
    projected = project_strip_attributes(mesh, strip_sides, edges, surface) if surface else 0
    mesh.normals_split_custom_set([tuple(n) for n in normals])
    return set_count, moved, worst, projected
