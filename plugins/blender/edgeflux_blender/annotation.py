"""Read edgeflux annotations (meshes[i].extras.edgeflux_v1) from a glTF/GLB.

Pure Python and numpy, no bpy: the harness and the Blender extension both
use it. The format is documented in the repository's README and
schema/edgeflux_v1.schema.json.
"""
import base64
import json
import os
import struct
import urllib.parse

import numpy as np

EXTRAS_KEY = "edgeflux_v1"
FLAG_CONCAVE = 1
FLAG_CLAMPED = 2
FLAG_FROM_EXTRAS = 4
FLAG_INCONSISTENT_WINDING = 8

_COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


class AnnotationError(Exception):
    """The file has no usable edgeflux annotation."""


def read_gltf(path):
    """(json, buffers) of a .gltf or .glb file."""
    with open(path, "rb") as f:
        data = f.read()
    bin_chunk = None
    if data[:4] == b"glTF":
        (json_len,) = struct.unpack_from("<I", data, 12)
        doc = json.loads(data[20:20 + json_len])
        at = 20 + json_len
        if at + 8 <= len(data):
            (bin_len,) = struct.unpack_from("<I", data, at)
            bin_chunk = data[at + 8:at + 8 + bin_len]
    else:
        doc = json.loads(data)
    buffers = []
    for i, b in enumerate(doc.get("buffers", [])):
        uri = b.get("uri")
        if uri is None:
            buffers.append(bin_chunk if i == 0 else b"")
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            with open(os.path.join(os.path.dirname(path), urllib.parse.unquote(uri)), "rb") as f:
                buffers.append(f.read())
    return doc, buffers


def _accessor(doc, buffers, index):
    a = doc["accessors"][index]
    view = doc["bufferViews"][a["bufferView"]]
    dtype = np.dtype(_COMPONENT[a["componentType"]]).newbyteorder("<")
    width = _WIDTH[a["type"]]
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    raw = np.frombuffer(buffers[view["buffer"]], dtype=dtype, count=a["count"] * width, offset=start)
    return raw.reshape(a["count"], width) if width > 1 else raw.copy()


class MeshEdges:
    """One mesh's annotated edges, as numpy arrays in glTF mesh space."""

    def __init__(self, mesh_index, name, record, arrays):
        self.mesh_index = mesh_index
        self.name = name
        self.record = record
        n = record["edge_count"]
        empty3 = np.zeros((0, 3), np.float32)
        self.p0 = arrays.get("p0", empty3)
        self.p1 = arrays.get("p1", empty3)
        self.normal_a = arrays.get("normal_a", empty3)
        self.normal_b = arrays.get("normal_b", empty3)
        self.radius = arrays.get("radius", np.zeros(0, np.float32))
        self.phi = arrays.get("phi", np.zeros((0, 2), np.float32))
        self.flags = arrays.get("flags", np.zeros(0, np.uint8))
        self.faces = arrays.get("faces", np.zeros((0, 2), np.uint32))
        assert len(self.p0) == n, "edge_count disagrees with the arrays"

    def __len__(self):
        return len(self.radius)

    @property
    def angle(self):
        """Turning angle θ of each edge (radians)."""
        return self.phi[:, 1] - self.phi[:, 0]

    @property
    def concave(self):
        return (self.flags & FLAG_CONCAVE) != 0

    @property
    def tangent_offset(self):
        """Distance from the sharp edge to where the fillet meets each face: r·tan(θ/2)."""
        return self.radius * np.tan(self.angle / 2.0)

    @property
    def weld_tolerance(self):
        return float(self.record["settings"]["weld_tolerance"])


def read_annotation(path):
    """The annotated meshes of `path`: a list of MeshEdges, one per mesh that
    carries meshes[i].extras.edgeflux_v1. Raises AnnotationError if none."""
    doc, buffers = read_gltf(path)
    out = []
    for i, mesh in enumerate(doc.get("meshes", [])):
        record = (mesh.get("extras") or {}).get(EXTRAS_KEY)
        if not isinstance(record, dict):
            continue
        if record.get("version") != 1:
            raise AnnotationError(f"{path}: meshes[{i}]: unsupported edgeflux annotation version {record.get('version')}")
        arrays = {k: _accessor(doc, buffers, a) for k, a in record.get("accessors", {}).items()}
        # An unnamed mesh is named as Blender's importer names it, so that
        # fillets.find_mesh_objects finds its objects.
        out.append(MeshEdges(i, mesh.get("name") or f"Mesh_{i}", record, arrays))
    if not out:
        raise AnnotationError(f"{path}: no mesh carries an edgeflux annotation (run `edgeflux annotate` first)")
    return out


def gltf_to_blender(points):
    """glTF (x, y, z) to Blender (x, -z, y), as Blender's importer converts."""
    p = np.asarray(points, dtype=np.float64)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)
