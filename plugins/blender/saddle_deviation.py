"""How far Blender's bevel patch lies from edgeflux's saddle torus at each
vertex where two convex fillets meet a concave one.

    cargo run --release --example probe_saddles -- SCENE.glb > saddles.jsonl
    PYTHON plugins/blender/saddle_deviation.py SCENE.glb saddles.jsonl

The scene is imported and bevelled as reference.py does it (exact arcs on
every fillet); every vertex of the bevelled mesh within the patch's region
(height 0..r above the ball centres' plane, between the two fillets' end
planes, nearer the cove's axis than 2r) is measured against the torus of
major radius 2r and tube r about that axis. Prints, per saddle, the
vertices measured and their largest and mean distance in units of r.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import reference  # noqa: E402
from edgeflux_blender import annotation as ann  # noqa: E402


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    scene_path, saddles_path = argv
    with open(saddles_path) as f:
        saddles = [json.loads(line) for line in f if line.strip()]
    reference.import_scene(scene_path)
    reference.apply_all_fillets(ann.read_annotation(scene_path))
    points = []
    for obj in bpy.data.objects:
        if obj.type == "MESH":
            for v in obj.data.vertices:
                b = obj.matrix_world @ v.co
                points.append((b.x, b.z, -b.y))  # Blender's Z-up to glTF's Y-up
    points = np.array(points)
    for s in saddles:
        axis, up = np.array(s["axis"]), np.array(s["up"])
        start, across = np.array(s["start"]), np.array(s["across"])
        r, sweep = s["radius"], s["sweep"]
        rel = points - axis
        z = rel @ up
        radial = rel - np.outer(z, up)
        d = np.linalg.norm(radial, axis=1)
        h = -radial / np.maximum(d, 1e-300)[:, None]
        psi = np.arctan2(h @ across, h @ start)
        tiny = 1e-6 * r
        inside = (z >= -tiny) & (z <= r + tiny) & (psi >= -1e-6) & (psi <= sweep + 1e-6)
        inside &= (d < 2 * r + tiny) & (d > 0.5 * r)
        dist = np.abs(np.sqrt((d - 2 * r) ** 2 + z ** 2) - r)[inside] / r
        worst = float(dist.max()) if dist.size else math.nan
        mean = float(dist.mean()) if dist.size else math.nan
        print(f"saddle at vertex {s['vertex']}: {dist.size} vertices, "
              f"distance from the torus {worst:.4f} r at most, {mean:.4f} r on average")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
