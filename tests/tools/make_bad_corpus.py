"""Write the bad-input corpus into fixtures/bad/ (plain Python, no deps).

Each case is a small glTF or GLB that breaks one rule. `expected.json` maps
each file to a fragment that the error message must contain, so the test
checks that the error names the place, not just that it failed.
Run: python3 tests/tools/make_bad_corpus.py fixtures/bad
"""
import base64
import json
import math
import os
import struct
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "fixtures/bad"
os.makedirs(out, exist_ok=True)
expected = {}


def triangle_bin(positions=None, indices=(0, 1, 2)):
    positions = positions or [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    data = b"".join(struct.pack("<3f", *p) for p in positions)
    idx = b"".join(struct.pack("<H", i) for i in indices)
    while len(idx) % 4:
        idx += b"\0"
    return data, idx


def doc(pos_len, idx_len, count=3, index_count=3, buffer=None):
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": index_count, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": idx_len},
        ],
        "buffers": [buffer or {"byteLength": pos_len + idx_len}],
    }


def glb(j, binary):
    text = json.dumps(j).encode()
    while len(text) % 4:
        text += b" "
    while len(binary) % 4:
        binary += b"\0"
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(text)) + b"JSON" + text
            + struct.pack("<I", len(binary)) + b"BIN\0" + binary)


def write(name, data, must_contain):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(out, name), mode) as f:
        f.write(data)
    expected[name] = must_contain


def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(b).decode()


pos, idx = triangle_bin()
good = glb(doc(len(pos), len(idx)), pos + idx)
write("truncated.glb", good[: len(good) // 2], "truncated")
write("invalid_json.gltf", '{"asset": {"version": "2.0"}, "meshes": [', "invalid glTF JSON")
write("missing_bin.gltf", json.dumps(doc(len(pos), len(idx), buffer={"uri": "does_not_exist.bin", "byteLength": 42})),
      "buffers[0]")
write("escaping_uri.gltf", json.dumps(doc(len(pos), len(idx), buffer={"uri": "../../secret.bin", "byteLength": 42})),
      "outside the input's directory")
pos_oob, idx_oob = triangle_bin(indices=(0, 1, 7))
j = doc(len(pos_oob), len(idx_oob), buffer={"uri": data_uri(pos_oob + idx_oob), "byteLength": len(pos_oob + idx_oob)})
write("index_out_of_range.gltf", json.dumps(j), "indices")
j = doc(len(pos), len(idx), count=3000, buffer={"uri": data_uri(pos + idx), "byteLength": len(pos + idx)})
write("accessor_too_long.gltf", json.dumps(j), "accessors[0]")
pos_nan, _ = triangle_bin(positions=[(0, 0, 0), (math.nan, 0, 0), (0, 1, 0)])
j = doc(len(pos_nan), len(idx), buffer={"uri": data_uri(pos_nan + idx), "byteLength": len(pos_nan + idx)})
write("nan_positions.gltf", json.dumps(j), "NaN")
j = doc(len(pos), len(idx))
j["buffers"][0]["byteLength"] = 1 << 40
write("huge_declared_size.glb", glb(j, pos + idx), "byteLength")
huge = bytearray(good)
struct.pack_into("<I", huge, 8, 0xFFFFFFF0)
write("huge_glb_header.glb", bytes(huge), "truncated")
write("no_meshes.gltf", json.dumps({"asset": {"version": "2.0"}, "scenes": [{"nodes": []}], "scene": 0}), "no meshes")
j = doc(len(pos), len(idx), buffer={"uri": data_uri(pos + idx), "byteLength": len(pos + idx)})
j["extensionsUsed"] = ["KHR_draco_mesh_compression"]
j["extensionsRequired"] = ["KHR_draco_mesh_compression"]
write("draco_required.gltf", json.dumps(j), "KHR_draco_mesh_compression")
j = doc(len(pos), len(idx), buffer={"uri": data_uri(pos + idx), "byteLength": len(pos + idx)})
j["extensionsUsed"] = ["EXT_meshopt_compression"]
j["extensionsRequired"] = ["EXT_meshopt_compression"]
write("meshopt_required.gltf", json.dumps(j), "EXT_meshopt_compression")
j = doc(len(pos), len(idx), buffer={"uri": data_uri(pos + idx), "byteLength": len(pos + idx)})
j["nodes"] = [{"mesh": 0, "children": [1]}, {"children": [0]}]
write("node_cycle.gltf", json.dumps(j), "nodes[")
j = doc(len(pos), len(idx), buffer={"uri": "http://example.invalid/x.bin", "byteLength": 42})
write("remote_uri.gltf", json.dumps(j), "not supported")
write("empty_file.glb", b"", "invalid glTF JSON")
write("not_gltf.gltf", "this is not JSON at all\n", "invalid glTF JSON")

with open(os.path.join(out, "expected.json"), "w") as f:
    json.dump(expected, f, indent=2, sort_keys=True)
    f.write("\n")
print(f"wrote {len(expected)} bad files into {out}")
