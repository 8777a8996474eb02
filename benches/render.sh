#!/usr/bin/env bash
# Render speed against Cycles, side by side in one run, on this machine.
#
#  A. `edgeflux render` at 1920×1080 with four lights and shadows, on
#     generated assemblies of 100k and 1M triangles (annotated first), at the
#     default sampling (4×4, 16×16 at edges) and at a fast one (1×1, 4×4 at
#     edges); Cycles on the same unbevelled scene at 1 and 16 samples per
#     pixel (render time with its BVH build, not the import, from
#     plugins/blender/bench_cycles.py).
#  B. The edge pass alone at 1920×1080 on assemblies with about 20k and
#     200k feature edges: annotated with the defaults (every fillet clamped
#     to its faces, so no two meet in one radius and no corner is drawn),
#     and with one machined edge break, --radius 0.005 (a tenth of the
#     gears' module; about 0.1 px, with a corner patch wherever three
#     fillets meet).
#  C. Equal error: for each comparison scene, the per-pixel relative RMSE of
#     our edge layer against the committed Cycles reference, and the samples
#     at which Cycles' own render of the bevelled mesh (another seed) is as
#     close to that reference; its time there against ours.
#
# Rows go to benches/render_results.csv. Usage: bash benches/render.sh [A|B|C]...
# (EDGEFLUX_BENCH_SCENES="a b" limits C to those comparison scenes.)
set -euo pipefail
cd "$(dirname "$0")/.."
source tests/tools/env.sh
parts="${*:-A B C}"
cargo build --release --quiet
bin="$PWD/target/release/edgeflux"
work="${EDGEFLUX_BENCH_DIR:-$(mktemp -d)}"
mkdir -p "$work"
machine="$(nproc)-core $(free -g | awk "/Mem:/{print \$2}")GiB $(uname -m)"
date="$(date -u +%Y-%m-%d)"
csv=benches/render_results.csv
[ -f "$csv" ] || echo "date,machine,part,case,ours_s,cycles_s,ratio,notes" > "$csv"
row() { echo "$date,$machine,$*" >> "$csv"; }
# "rendered in T s (faces F s, edges E s)" → T F E
times_of() { sed -n 's/^rendered in \([0-9.]*\) s (faces \([0-9.]*\) s, edges \([0-9.]*\) s).*/\1 \2 \3/p'; }
assembly() {
  local n=$1
  [ -f "$work/assembly_${n}.annotated.glb" ] && return
  "$bin" fixtures "$work" --assembly "$n" >/dev/null
  "$bin" annotate -q "$work/assembly_$n.glb" -o "$work/assembly_${n}.annotated.glb"
}
# The same assembly with one edge break R everywhere: assembly_N.rR.annotated.glb.
assembly_broken() {
  local n=$1 r=$2
  assembly "$n"
  [ -f "$work/assembly_${n}.r${r}.annotated.glb" ] && return
  "$bin" annotate -q "$work/assembly_$n.glb" -o "$work/assembly_${n}.r${r}.annotated.glb" --radius "$r"
}
cycles_face() { # scene → "seconds_at_1spp seconds_at_16spp"
  "$EDGEFLUX_BPY_PYTHON" plugins/blender/bench_cycles.py "$1" --width 1920 --height 1080 --spp 1 --spp 16 2>/dev/null \
    | sed -n 's/^EDGEFLUX-JSON //p' \
    | python3 -c 'import json,sys; r=json.load(sys.stdin)["renders"]; print(r[0]["seconds"], r[1]["seconds"])'
}

if [[ " $parts " == *" A "* ]]; then
  printf "\nA. 1920×1080, 4 lights, shadows\n%-10s %-8s %9s %9s %9s %10s %10s %8s %8s\n" triangles sampling total_s faces_s edges_s cycles1_s cycles16_s x1 x16
  for n in 100000 1000000; do
    assembly "$n"
    scene="$work/assembly_${n}.annotated.glb"
    read -r c1 c16 < <(cycles_face "$scene")
    for mode in default fast; do
      flags=(); [ "$mode" = fast ] && flags=(--samples 1 --refine 4)
      read -r total faces edges < <("$bin" render "$scene" -o "$work/a.exr" --width 1920 --height 1080 "${flags[@]}" | times_of)
      x1=$(awk -v a="$c1" -v b="$total" 'BEGIN{printf "%.2f", a/b}')
      x16=$(awk -v a="$c16" -v b="$total" 'BEGIN{printf "%.2f", a/b}')
      printf "%-10s %-8s %9s %9s %9s %10.2f %10.2f %8s %8s\n" "$n" "$mode" "$total" "$faces" "$edges" "$c1" "$c16" "$x1" "$x16"
      row "A,${n}_tris_${mode},$total,$c1,$x1,cycles 1 spp; faces $faces s edges $edges s"
      row "A,${n}_tris_${mode},$total,$c16,$x16,cycles 16 spp"
    done
  done
fi

if [[ " $parts " == *" B "* ]]; then
  printf "\nB. edge pass, 1920×1080, 4 lights\n%-10s %-10s %8s %8s %9s\n" triangles radius edges corners edges_s
  for n in 34000 340000; do
    for radius in default 0.005; do
      scene="$work/assembly_${n}.annotated.glb"
      assembly "$n"
      if [ "$radius" != default ]; then
        assembly_broken "$n" "$radius"
        scene="$work/assembly_${n}.r${radius}.annotated.glb"
      fi
      out=$("$bin" render "$scene" -o "$work/b.exr" --width 1920 --height 1080)
      read -r total faces edges < <(echo "$out" | times_of)
      count=$(echo "$out" | sed -n 's/.* triangles, \([0-9]*\) edges.*/\1/p')
      corners=$(echo "$out" | sed -n 's/.* in view), \([0-9]*\) corner.*/\1/p')
      printf "%-10s %-10s %8s %8s %9s\n" "$n" "$radius" "$count" "$corners" "$edges"
      if [ "$radius" = default ]; then
        row "B,${count}_edges,$edges,,,edge pass only; total $total s"
      else
        row "B,${count}_edges_radius_${radius},$edges,,,edge pass only; $corners corners; total $total s"
      fi
    done
  done
fi

if [[ " $parts " == *" C "* ]]; then
  printf "\nC. equal error against Cycles (edge layer)\n%-18s %8s %9s %11s %10s %10s %8s\n" scene our_rmse ours_s cycles_spp cycles_s per_spp_s ratio
  python3 - "$bin" "$work" "$csv" "$date" "$machine" <<'PY'
import json, math, os, subprocess, sys
bin, work, csv, date, machine = sys.argv[1:6]
py = os.environ["EDGEFLUX_BPY_PYTHON"]
scenes = json.load(open("fixtures/comparison/scenes.json"))["scenes"]
# Every committed reference, also one outside scenes.json (textured_plastic,
# whose edge noise is over the suite's bound): its scene and size from its
# reference.json.
refs = "fixtures/comparison/references"
for d in sorted(os.listdir(refs)):
    if d not in scenes and os.path.isfile(f"{refs}/{d}/reference.json"):
        r = json.load(open(f"{refs}/{d}/reference.json"))
        scenes[d] = {"scene": r["scene"], "width": r["width"], "height": r["height"]}
only = os.environ.get("EDGEFLUX_BENCH_SCENES", "").split()
for name, cfg in scenes.items():
    if only and name not in only:
        continue
    w, h = str(cfg["width"]), str(cfg["height"])
    glb = f"fixtures/comparison/{cfg['scene']}"
    ref = f"fixtures/comparison/references/{name}"
    sub = ["--subpixel"] if cfg.get("subpixel") else []
    key = "rel_rmse_blur3" if sub else "rel_rmse"
    out = subprocess.run([bin, "render", glb, "-o", f"{work}/{name}.exr", "--width", w, "--height", h],
                         capture_output=True, text=True, check=True).stdout
    edges_s = float(out.split("edges ")[1].split(" s)")[0])
    j = f"{work}/{name}.json"
    subprocess.run([bin, "compare", f"{work}/{name}.exr", ref, "--layer", "edge", "--json", j] + sub,
                   capture_output=True, check=True)
    ours = json.load(open(j))["metrics"][key]
    points = []
    for spp in (16, 64, 256, 1024):
        d = f"{work}/cy_{name}_{spp}"
        subprocess.run([py, "plugins/blender/reference.py", glb, "--out", d, "--width", w, "--height", h,
                        "--layers", "edge", "--spp-edge", str(spp), "--seed", "7"], capture_output=True, check=True)
        t = json.load(open(f"{d}/reference.json"))["times"]["edge"]
        subprocess.run([bin, "compare", f"{d}/edge.exr", ref, "--layer", "edge", "--json", f"{d}/m.json"] + sub,
                       capture_output=True, check=True)
        points.append((spp, t, json.load(open(f"{d}/m.json"))["metrics"][key]))
    # Per-sample time from the largest render; error at N samples from the
    # measured points: between the two that bracket ours, interpolated as a
    # power law (straight in log N, log error); below the first, taken as
    # the first; beyond them, extrapolated with error ∝ N^-1/2.
    per_spp = points[-1][1] / points[-1][0]
    hit = next((i for i, p in enumerate(points) if p[2] <= ours), None)
    if hit == 0:
        spp_eq = points[0][0]
        note = "measured (at most the fewest samples tried)"
    elif hit is not None:
        (n0, _, e0), (n1, _, e1) = points[hit - 1], points[hit]
        spp_eq = n0 * (n1 / n0) ** (math.log(e0 / ours) / math.log(e0 / e1))
        note = f"interpolated between {n0} and {n1} spp"
    else:
        spp_eq = points[-1][0] * (points[-1][2] / ours) ** 2
        note = "extrapolated (error ∝ N^-1/2 from 1024 spp; the reference's own noise is a floor)"
    cycles_s = per_spp * spp_eq
    ratio = cycles_s / edges_s
    print(f"{name:18s} {ours:8.4f} {edges_s:9.3f} {spp_eq:11.0f} {cycles_s:10.1f} {per_spp:10.4f} {ratio:8.0f}  {note}")
    print("    cycles: " + ", ".join(f"{s} spp {e:.4f} in {t:.1f} s" for s, t, e in points))
    with open(csv, "a") as f:
        f.write(f"{date},{machine},C,{name},{edges_s},{cycles_s:.2f},{ratio:.1f},our {key} {ours:.4f}; cycles equal-error spp {spp_eq:.0f} ({note})\n")
PY
fi
