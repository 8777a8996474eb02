"""Read an edgeflux EXR with OpenEXR's own library and with Blender.

    PYTHON tests/tools/check_exr.py FILE WIDTH HEIGHT

Prints one line `EDGEFLUX-JSON {...}`: the channel names and pixel types
OpenEXR reports, the composite's total, and what Blender's image loader
makes of the file (its type, and the passes a compositor Image node offers).
"""
import json
import sys

import numpy as np
import OpenEXR


def main(path, width, height):
    f = OpenEXR.File(path)
    header = f.header()
    channels = {}
    for part in f.parts:
        for name, ch in part.channels.items():
            px = np.asarray(ch.pixels)
            channels[name] = {"dtype": str(px.dtype), "shape": list(px.shape)}
    comp = np.asarray(f.channels()["composite"].pixels, dtype=np.float64)
    out = {
        "compression": str(header.get("compression")),
        "channels": channels,
        "composite_sum": float(comp[..., :3].sum()),
        "size_ok": all(v["shape"][:2] == [height, width] for v in channels.values()),
    }
    import bpy

    # Blender reads the file as a multilayer image; its passes show up as
    # the outputs of a compositor Image node.
    img = bpy.data.images.load(path)
    scene = bpy.context.scene
    scene.use_nodes = True
    node = scene.node_tree.nodes.new("CompositorNodeImage")
    node.image = img
    out["blender"] = {"type": img.type, "passes": sorted(o.name for o in node.outputs if o.enabled)}
    print("EDGEFLUX-JSON " + json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
