"""The Cycles reference suite: committed references, their cache, their noise
and the harness's self-checks. Run with a Python that has bpy:

    PYTHON plugins/blender/suite.py render [NAME ...] [--force]
        Render the references of the comparison scenes whose committed copy
        is missing or stale (or all named ones with --force) into
        fixtures/comparison/references/NAME/, each twice with different seeds
        to measure and record its noise.
    PYTHON plugins/blender/suite.py check [--json FILE]
        The harness's self-checks: a plane under a point light against the
        analytic radiance; the fillet radius measured on the generated
        geometry; each reference's recorded noise against its bound; every
        committed reference current (a stale one is re-rendered into the
        cache and reported); and one scene rendered afresh and compared with
        its committed reference within the recorded noise.
    PYTHON plugins/blender/suite.py path NAME
        Print the directory of NAME's current reference (committed, cached,
        or rendered now).

Scenes and their settings are listed in fixtures/comparison/scenes.json.
The cache is $EDGEFLUX_CACHE/references (default ~/.cache/edgeflux).
A reference is identified by a SHA-256 of the scene file (with its
annotation), the plugin's source, Blender's version, the resolution, the
sample count and the seed.
"""
import argparse
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

from edgeflux_blender import metrics  # noqa: E402
from edgeflux_blender.png import read_gray_png  # noqa: E402

COMPARISON = os.path.join(ROOT, "fixtures", "comparison")
COMMITTED = os.path.join(COMPARISON, "references")
LAYERS = ("face", "edge", "full")
#: The files a reference render depends on (its cache key includes them).
RENDER_SOURCES = [os.path.join(HERE, p) for p in (
    "reference.py",
    "edgeflux_blender/annotation.py",
    "edgeflux_blender/fillets.py",
    "edgeflux_blender/render.py",
    "edgeflux_blender/png.py",
)]
#: The files the masks and edge ids depend on (a cheaper, separate stage).
MASK_SOURCES = [os.path.join(HERE, p) for p in (
    "reference.py",
    "reference_masks.py",
    "edgeflux_blender/annotation.py",
    "edgeflux_blender/fillets.py",
    "edgeflux_blender/masks.py",
    "edgeflux_blender/render.py",
    "edgeflux_blender/png.py",
)]


def cache_root():
    base = os.environ.get("EDGEFLUX_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "edgeflux")
    return os.path.join(base, "references")


def load_scenes():
    with open(os.path.join(COMPARISON, "scenes.json")) as f:
        return json.load(f)["scenes"]


def blender_version():
    out = subprocess.run([sys.executable, "-c", "import bpy; print(bpy.app.version_string)"],
                         capture_output=True, text=True, check=True)
    return out.stdout.strip().splitlines()[-1]


_VERSION = None


def spp_args(spp):
    """reference.py arguments for a per-layer sample count (a number, or
    {"face": N, "edge": N, "full": N})."""
    if isinstance(spp, int):
        return ["--spp", str(spp)]
    return [x for layer in LAYERS for x in (f"--spp-{layer}", str(spp[layer]))]


def reference_hash(scene_path, width, height, spp, seed, sources=None):
    """SHA-256 of everything a reference (or with `sources`, its masks)
    depends on."""
    global _VERSION
    if _VERSION is None:
        _VERSION = blender_version()
    h = hashlib.sha256()
    with open(scene_path, "rb") as f:
        h.update(f.read())
    for path in sources or RENDER_SOURCES:
        h.update(os.path.relpath(path, HERE).encode())
        with open(path, "rb") as f:
            h.update(f.read())
    h.update(f"{_VERSION}|{width}x{height}|spp {json.dumps(spp, sort_keys=True)}|seed {seed}".encode())
    return h.hexdigest()


def render_reference(scene_path, out, width, height, spp, seed, layers=LAYERS):
    os.makedirs(out, exist_ok=True)
    cmd = [sys.executable, os.path.join(HERE, "reference.py"), scene_path, "--out", out,
           "--width", str(width), "--height", str(height), *spp_args(spp), "--seed", str(seed),
           "--layers", ",".join(layers)]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"reference.py failed for {scene_path}:\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}")
    with open(os.path.join(out, "reference.json")) as f:
        return json.load(f)


def masks_hash(cfg):
    return reference_hash(os.path.join(COMPARISON, cfg["scene"]), cfg["width"], cfg["height"], "masks", 0,
                          sources=MASK_SOURCES)


def ensure_masks(cfg, directory):
    """Recompute a reference's masks and edge ids if their code changed;
    returns True when they were recomputed."""
    want = masks_hash(cfg)
    path = os.path.join(directory, "masks.json")
    try:
        with open(path) as f:
            if json.load(f).get("hash") == want:
                return False
    except (OSError, ValueError):
        pass
    cmd = [sys.executable, os.path.join(HERE, "reference_masks.py"), os.path.join(COMPARISON, cfg["scene"]),
           "--out", directory, "--width", str(cfg["width"]), "--height", str(cfg["height"])]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"reference_masks.py failed:\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}")
    with open(path, "w") as f:
        json.dump({"hash": want}, f)
        f.write("\n")
    return True


def exclusion_mask(ref_dir):
    """Pixels left out of strict checks: corners and approximate edges."""
    mask = None
    for name in ("mask_corners.png", "mask_approximate.png"):
        path = os.path.join(ref_dir, name)
        if os.path.exists(path):
            m = read_gray_png(path) > 127
            mask = m if mask is None else (mask | m)
    return mask


def noise_of(a_dir, b_dir, layers=LAYERS):
    """Noise of one render (of each of `layers`), estimated from two with
    different seeds: the metrics of their difference divided by √2
    (independent noise adds in quadrature), over the covered pixels
    outside the exclusion mask (for the fillet layers; the face layer over
    all its covered pixels). Also sigma_flux, the standard deviation of the
    total flux, from the sum of squared pixel differences."""
    exclude = exclusion_mask(a_dir)
    out = {}
    for layer in layers:
        a = metrics.read_exr_rgb(os.path.join(a_dir, f"{layer}.exr"))
        b = metrics.read_exr_rgb(os.path.join(b_dir, f"{layer}.exr"))
        cov = metrics.covered(0.5 * (a + b))
        # As `edgeflux compare` measures: the masks (corners, approximate
        # fillets) concern the fillets, so the face layer keeps every pixel.
        mask = cov if (exclude is None or layer == "face") else (cov & ~exclude)
        m = metrics.compare(a, b, mask)
        sigma_flux = float(np.sqrt(np.sum((a[mask] - b[mask]) ** 2) / 2.0))
        out[layer] = {
            "flux": abs(m["flux_ratio"] - 1.0) / math.sqrt(2.0),
            "sigma_flux_relative": sigma_flux / max(abs(m["flux_reference"]), 1e-30),
            "rel_rmse": m["rel_rmse"] / math.sqrt(2.0),
            "rel_rmse_blur3": m["rel_rmse_blur3"] / math.sqrt(2.0),
            "rel_mae": m["rel_mae"] / math.sqrt(2.0),
            "pixels": m["pixels"],
        }
    return out


def render_with_noise(name, cfg, out):
    """Render `name` into `out` with its seed, and again with seed + 1 to
    record the noise. Returns the reference record."""
    scene_path = os.path.join(COMPARISON, cfg["scene"])
    w, h, spp, seed = cfg["width"], cfg["height"], cfg["spp"], cfg["seed"]
    # The key is taken before rendering, so that sources edited meanwhile
    # make the result stale rather than mislabelled.
    key = reference_hash(scene_path, w, h, spp, seed)
    t = time.perf_counter()
    mask_key = masks_hash(cfg)
    record = render_reference(scene_path, out, w, h, spp, seed)
    with tempfile.TemporaryDirectory() as second:
        render_reference(scene_path, second, w, h, spp, seed + 1)
        record["noise"] = noise_of(out, second)
    record["hash"] = key
    record["render_seconds"] = time.perf_counter() - t
    with open(os.path.join(out, "masks.json"), "w") as f:
        json.dump({"hash": mask_key}, f)
        f.write("\n")
    with open(os.path.join(out, "reference.json"), "w") as f:
        json.dump(record, f, indent=2, sort_keys=True)
        f.write("\n")
    return record


def current_reference(name, cfg, render_if_missing=True):
    """(directory, status) of the current reference of `name`: the committed
    one when its hash matches, else the cache, else rendered into the cache
    now. status is 'committed', 'cached' or 'rendered'."""
    scene_path = os.path.join(COMPARISON, cfg["scene"])
    want = reference_hash(scene_path, cfg["width"], cfg["height"], cfg["spp"], cfg["seed"])
    committed = os.path.join(COMMITTED, name)
    for directory, status in ((committed, "committed"), (os.path.join(cache_root(), want), "cached")):
        try:
            with open(os.path.join(directory, "reference.json")) as f:
                if json.load(f).get("hash") == want:
                    if ensure_masks(cfg, directory):
                        print(f"*** {name}: masks and edge ids were older than their code; recomputed in {directory}",
                              file=sys.stderr)
                    return directory, status
        except (OSError, ValueError):
            pass
    if not render_if_missing:
        return None, "stale"
    target = os.path.join(cache_root(), want)
    tmp = target + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    render_with_noise(name, cfg, tmp)
    shutil.rmtree(target, ignore_errors=True)
    os.replace(tmp, target)
    return target, "rendered"


def check_plane(tolerance=1e-3):
    """A diffuse plane under a point light equals E·ρ/π with E = I cos/d²,
    I = P/(4π): Cycles' units as the harness assumes them."""
    code = r'''
import bpy, math, sys, json
import numpy as np
sys.path.insert(0, sys.argv[1])
from edgeflux_blender import render
from edgeflux_blender.metrics import read_exr_rgb
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
bpy.ops.mesh.primitive_plane_add(size=2.0)
plane = bpy.context.object
mat = bpy.data.materials.new("white"); mat.use_nodes = True
nodes = mat.node_tree.nodes; nodes.clear()
diffuse = nodes.new("ShaderNodeBsdfDiffuse"); diffuse.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1)
out = nodes.new("ShaderNodeOutputMaterial"); mat.node_tree.links.new(diffuse.outputs[0], out.inputs[0])
plane.data.materials.append(mat)
h, power = 1.5, 100.0
bpy.ops.object.light_add(type="POINT", location=(0.3, -0.2, h)); bpy.context.object.data.energy = power
bpy.ops.object.camera_add(location=(0, 0, 5)); cam = bpy.context.object
cam.data.type = "ORTHO"; cam.data.ortho_scale = 2.0; scene.camera = cam
render.configure(scene, 64, 64, 256, 1)
path = sys.argv[2] + "/plane.exr"
render.render_to(scene, path)
img = read_exr_rgb(path)[..., 0]
# Expected box-filtered radiance: the analytic value averaged over each
# pixel with 8x8 subsamples.
n, sub = 64, 8
s = (np.arange(n * sub) + 0.5) / (n * sub) * 2.0 - 1.0
x, y = np.meshgrid(s, -s)
d2 = (x - 0.3) ** 2 + (y + 0.2) ** 2 + h * h
L = 0.8 / math.pi * (power / (4 * math.pi)) * h / d2 ** 1.5
expected = L.reshape(n, sub, n, sub).mean(axis=(1, 3))
rel = np.abs(img - expected) / expected
print("PLANE " + json.dumps({"max_rel": float(rel.max()), "mean_rel": float(rel.mean()), "mean_ratio": float(img.mean() / expected.mean())}))
'''
    with tempfile.TemporaryDirectory() as tmp:
        run = subprocess.run([sys.executable, "-c", code, HERE, tmp], capture_output=True, text=True)
        line = next((l for l in run.stdout.splitlines() if l.startswith("PLANE ")), None)
        if run.returncode != 0 or line is None:
            return {"ok": False, "error": run.stderr[-2000:]}
        r = json.loads(line[6:])
        r["tolerance"] = tolerance
        r["ok"] = r["max_rel"] <= tolerance and abs(r["mean_ratio"] - 1.0) <= tolerance
        return r


def check_close_fillets(tolerance=1e-3):
    """fillets.measure_radius on a slab three radii thick, its four top and
    four bottom edges filleted: each fillet must measure at its radius,
    though the cut plane through an edge's midpoint also crosses the
    fillet below or above it, within the reach the measure looks in (a
    gear's tooth roots lie as close)."""
    code = r'''
import bpy, math, sys, json
import numpy as np
sys.path.insert(0, sys.argv[1])
from edgeflux_blender import annotation as ann, fillets, render
bpy.ops.wm.read_factory_settings(use_empty=True)
r, thick = 0.02, 0.06
bpy.ops.mesh.primitive_cube_add(size=1.0)
slab = bpy.context.object
for v in slab.data.vertices:
    v.co.z = (v.co.z + 0.5) * thick
slab.data.materials.append(bpy.data.materials.new("slab"))
# The eight edges in glTF space ((x, y, z) there is Blender's (x, z, -y)).
to_gltf = lambda p: (p[0], p[2], -p[1])
p0, p1, na, nb = [], [], [], []
for z, up in ((thick, 1.0), (0.0, -1.0)):
    for a, b, out in (((-.5, -.5), (.5, -.5), (0, -1)), ((.5, -.5), (.5, .5), (1, 0)),
                      ((.5, .5), (-.5, .5), (0, 1)), ((-.5, .5), (-.5, -.5), (-1, 0))):
        p0.append(to_gltf((a[0], a[1], z))); p1.append(to_gltf((b[0], b[1], z)))
        na.append(to_gltf((0.0, 0.0, up))); nb.append(to_gltf((out[0], out[1], 0.0)))
n = len(p0)
arrays = {"p0": np.array(p0, np.float32), "p1": np.array(p1, np.float32),
          "normal_a": np.array(na, np.float32), "normal_b": np.array(nb, np.float32),
          "radius": np.full(n, r, np.float32), "phi": np.tile(np.float32([0.0, math.pi / 2]), (n, 1)),
          "flags": np.zeros(n, np.uint8), "faces": np.zeros((n, 2), np.uint32)}
edges = ann.MeshEdges(0, slab.data.name, {"edge_count": n, "settings": {"weld_tolerance": 1e-6}}, arrays)
slot = render.add_fillet_slot(slab)
shading = fillets.shading_normals(slab.data, edges)
fillets.apply_fillets(slab, edges, material_index=slot)
fillets.bake_exact_fillets(slab, edges, shading, slot)
error, measured = fillets.measure_radius(slab, edges, slot, all_edges=True)
print("CLOSE " + json.dumps({"radius_relative_error": error, "edges_measured": measured, "edges": n}))
'''
    run = subprocess.run([sys.executable, "-c", code, HERE], capture_output=True, text=True)
    line = next((l for l in run.stdout.splitlines() if l.startswith("CLOSE ")), None)
    if run.returncode != 0 or line is None:
        return {"ok": False, "error": (run.stdout + run.stderr)[-2000:]}
    r = json.loads(line[6:])
    r["tolerance"] = tolerance
    r["ok"] = r["radius_relative_error"] <= tolerance and r["edges_measured"] == r["edges"]
    return r


def compare_dirs(fresh, committed, noise):
    """The fresh render against the committed one: each layer's relative
    RMSE within 1.5× what two seeds gave (√2 σ, plus a floor of 1e-6), and
    its total flux within 4 standard deviations of the difference of two
    renders (4·√2·σ_flux)."""
    exclude = exclusion_mask(committed)
    out, ok = {}, True
    for layer in LAYERS:
        a = metrics.read_exr_rgb(os.path.join(fresh, f"{layer}.exr"))
        b = metrics.read_exr_rgb(os.path.join(committed, f"{layer}.exr"))
        cov = metrics.covered(b)
        mask = cov if exclude is None else (cov & ~exclude)
        m = metrics.compare(a, b, mask)
        n = noise[layer]
        rmse_bound = 1.5 * math.sqrt(2.0) * n["rel_rmse"] + 1e-6
        flux_bound = 4.0 * math.sqrt(2.0) * n["sigma_flux_relative"] + 1e-6
        layer_ok = m["rel_rmse"] <= rmse_bound and abs(m["flux_ratio"] - 1.0) <= flux_bound
        ok &= layer_ok
        out[layer] = {"rel_rmse": m["rel_rmse"], "rel_rmse_bound": rmse_bound,
                      "flux_error": abs(m["flux_ratio"] - 1.0), "flux_bound": flux_bound, "ok": layer_ok}
    return ok, out


def cmd_render(args):
    scenes = load_scenes()
    names = args.names or list(scenes)
    for name in names:
        cfg = scenes[name]
        target = os.path.join(COMMITTED, name)
        directory, status = current_reference(name, cfg, render_if_missing=False)
        if status == "committed" and not args.force:
            print(f"{name}: current")
            continue
        tmp = target + ".partial"
        shutil.rmtree(tmp, ignore_errors=True)
        record = render_with_noise(name, cfg, tmp)
        shutil.rmtree(target, ignore_errors=True)
        os.replace(tmp, target)
        print(f"{name}: rendered in {record['render_seconds']:.1f} s, noise {json.dumps(record['noise'])}")
    return 0


def cmd_check(args):
    scenes = load_scenes()
    report = {"plane": check_plane(), "close_fillets": check_close_fillets(), "scenes": {}, "fresh": None}
    ok = report["plane"]["ok"] and report["close_fillets"]["ok"]
    fresh_name = next((n for n, c in scenes.items() if c.get("fresh")), next(iter(scenes)))
    for name, cfg in scenes.items():
        directory, status = current_reference(name, cfg)
        with open(os.path.join(directory, "reference.json")) as f:
            record = json.load(f)
        entry = {"status": status, "directory": directory}
        if status != "committed":
            print(f"*** {name}: the committed reference is stale or missing; re-rendered into the cache "
                  f"({directory}). Commit it with: suite.py render {name}", file=sys.stderr)
        # Fillets: every annotated edge matched, exact ones measured at the
        # annotated radius (0.1%), approximate ones listed.
        fillets_ok = all(f["unmatched"] == 0 for f in record["fillets"])
        radius_ok = all(f["radius_relative_error"] <= 1e-3 and f["radius_edges_measured"] > 0
                        for f in record["fillets"] if f["edges"] > len(f["approximate"]))
        entry["radius_relative_error"] = max(f["radius_relative_error"] for f in record["fillets"])
        entry["approximate_edges"] = sum(len(f["approximate"]) for f in record["fillets"])
        bounds = cfg["noise_bounds"]
        noise_ok = True
        for layer, limits in bounds.items():
            for metric, limit in limits.items():
                value = record["noise"][layer][metric]
                if not value <= limit:
                    noise_ok = False
                    entry.setdefault("noise_failures", []).append(f"{layer}.{metric} = {value:.3g} > {limit}")
        entry["noise"] = record["noise"]
        entry["ok"] = fillets_ok and radius_ok and noise_ok
        ok &= entry["ok"]
        report["scenes"][name] = entry
    # One scene rendered afresh with another seed, against its reference.
    cfg = scenes[fresh_name]
    with tempfile.TemporaryDirectory() as fresh:
        render_reference(os.path.join(COMPARISON, cfg["scene"]), fresh, cfg["width"], cfg["height"],
                         cfg["spp"], cfg["seed"] + 2)
        directory = report["scenes"][fresh_name]["directory"]
        fresh_ok, detail = compare_dirs(fresh, directory, report["scenes"][fresh_name]["noise"])
    report["fresh"] = {"scene": fresh_name, "ok": fresh_ok, "layers": detail}
    ok &= fresh_ok
    report["ok"] = bool(ok)
    text = json.dumps(report, indent=2, sort_keys=True)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    print("EDGEFLUX-JSON " + json.dumps(report, sort_keys=True))
    return 0 if ok else 1


def cmd_path(args):
    scenes = load_scenes()
    if args.name not in scenes:
        print(f"error: unknown scene '{args.name}'; known: {', '.join(scenes)}", file=sys.stderr)
        return 2
    directory, _ = current_reference(args.name, scenes[args.name])
    print(directory)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render")
    r.add_argument("names", nargs="*")
    r.add_argument("--force", action="store_true")
    c = sub.add_parser("check")
    c.add_argument("--json")
    p = sub.add_parser("path")
    p.add_argument("name")
    args = ap.parse_args()
    return {"render": cmd_render, "check": cmd_check, "path": cmd_path}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
