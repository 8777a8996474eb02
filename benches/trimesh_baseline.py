"""The baseline for `benches/compare.sh`: trimesh doing annotate's job.

Load the GLB, merge vertices by position, compute face adjacency angles and
count the edges sharper than 30 degrees (the same job as edgeflux annotate,
without writing). Prints JSON with the job's time, excluding Python's start
and imports, and the sharp-edge count.
"""
import json
import sys
import time

import numpy as np
import trimesh

t0 = time.perf_counter()
mesh = trimesh.load(sys.argv[1], force="mesh", process=False)
mesh.merge_vertices(merge_tex=True, merge_norm=True)
angles = mesh.face_adjacency_angles
sharp = int(np.count_nonzero(angles > np.radians(30.0)))
elapsed = time.perf_counter() - t0
print(json.dumps({"seconds": elapsed, "sharp": sharp, "faces": len(mesh.faces)}))
