"""(Re)compute the masks and edge ids of a reference, without rendering.

    PYTHON plugins/blender/reference_masks.py SCENE.(gltf|glb) --out DIR [--width W] [--height H]

Writes DIR/mask_corners.png, DIR/mask_approximate.png and DIR/edge_ids.exr
for the scene as reference.py bevels it (see edgeflux_blender/masks.py).
suite.py runs it when the masks of a reference are older than their code.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import reference  # noqa: E402
from edgeflux_blender import annotation as ann  # noqa: E402
from edgeflux_blender import masks, render  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--out", required=True)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    args = ap.parse_args(argv)
    try:
        edges_by_mesh = ann.read_annotation(args.scene)
    except (ann.AnnotationError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    scene = reference.import_scene(args.scene)
    render.configure(scene, args.width, args.height, 1, 1)
    placements, _, _, infos = reference.apply_all_fillets(edges_by_mesh)
    counts = masks.write_all(scene, scene.camera, placements, reference.approximate_by_mesh(placements, infos), args.out)
    print("EDGEFLUX-JSON " + json.dumps(counts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
