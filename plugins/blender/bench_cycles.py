"""Time Cycles on an unbevelled scene, for benches/render.sh.

    PYTHON plugins/blender/bench_cycles.py SCENE.glb --width W --height H --spp N [--spp N ...]

Imports the scene with Blender's glTF importer, applies the reference
settings of edgeflux_blender.render (box filter, direct light only, no
adaptive sampling or denoising, CPU), renders once per --spp value and
prints one line `EDGEFLUX-JSON {...}` with the import time and, per sample
count, the render time (BVH build included, as a user waits for it) and the
output's mean value. Nothing else is computed: no masks, no fillets.
"""
import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

from edgeflux_blender import render  # noqa: E402


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--width", type=int, required=True)
    ap.add_argument("--height", type=int, required=True)
    ap.add_argument("--spp", type=int, action="append", required=True)
    args = ap.parse_args(argv)
    t = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=os.path.abspath(args.scene))
    scene = bpy.context.scene
    imported = time.perf_counter() - t
    out = {"scene": os.path.basename(args.scene), "import_seconds": imported, "renders": []}
    with tempfile.TemporaryDirectory() as tmp:
        for spp in args.spp:
            render.configure(scene, args.width, args.height, spp, 1)
            t = time.perf_counter()
            render.render_to(scene, os.path.join(tmp, f"face_{spp}.exr"))
            out["renders"].append({"spp": spp, "seconds": time.perf_counter() - t})
    print("EDGEFLUX-JSON " + json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
