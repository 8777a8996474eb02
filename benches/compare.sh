#!/usr/bin/env bash
# Annotate speed and memory against trimesh, side by side in one run.
#
# For generated assemblies of 10k, 100k and 1M triangles: edgeflux annotate
# (load, weld, detect, fit, write GLB) and trimesh (load, merge vertices,
# face adjacency angles; no writing) run alternately, RUNS times each. Prints
# medians, peak memory against the input's size, and the ratio; appends the
# rows to benches/results.csv. Usage: bash benches/compare.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
source tests/tools/env.sh
runs="${1:-5}"
cargo build --release --quiet
bin=target/release/edgeflux
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
machine="$(nproc)-core $(free -g | awk "/Mem:/{print \$2}")GiB $(uname -m)"
date="$(date -u +%Y-%m-%d)"
[ -f benches/results.csv ] || echo "date,machine,triangles,input_mb,edgeflux_s,edgeflux_peak_mb,trimesh_job_s,trimesh_process_s,ratio_job,ratio_process" > benches/results.csv
printf "%-10s %9s %12s %14s %14s %16s %8s\n" triangles input_MB edgeflux_s peak/input trimesh_job_s trimesh_process_s ratio
for n in 10000 100000 1000000; do
  "$bin" fixtures "$work" --assembly "$n" >/dev/null
  in="$work/assembly_$n.glb"
  size=$(stat -c %s "$in")
  : > "$work/ours"; : > "$work/peak"; : > "$work/theirs"; : > "$work/theirs_proc"
  for _ in $(seq "$runs"); do
    t0=$(date +%s.%N)
    /usr/bin/time -f "%M" -o "$work/t" "$bin" annotate -q "$in" -o "$work/out.glb" --radius 0.005
    t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.4f\n", b-a}' >> "$work/ours"; cat "$work/t" >> "$work/peak"
    t0=$(date +%s.%N)
    "$EDGEFLUX_BPY_PYTHON" benches/trimesh_baseline.py "$in" > "$work/j"
    t1=$(date +%s.%N)
    python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["seconds"])' "$work/j" >> "$work/theirs"
    awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.4f\n", b-a}' >> "$work/theirs_proc"
  done
  ours=$(median < "$work/ours"); peak=$(median < "$work/peak"); theirs=$(median < "$work/theirs"); proc=$(median < "$work/theirs_proc")
  mb=$(awk -v b="$size" 'BEGIN{printf "%.1f", b/1e6}')
  peak_ratio=$(awk -v k="$peak" -v b="$size" 'BEGIN{printf "%.1f", k*1024/b}')
  ratio=$(awk -v a="$theirs" -v b="$ours" 'BEGIN{printf "%.2f", (b>0)?a/b:0}')
  ratio_proc=$(awk -v a="$proc" -v b="$ours" 'BEGIN{printf "%.2f", (b>0)?a/b:0}')
  printf "%-10s %9s %12s %13sx %14.3f %16s %7sx\n" "$n" "$mb" "$ours" "$peak_ratio" "$theirs" "$proc" "$ratio"
  echo "$date,$machine,$n,$mb,$ours,$((peak/1024)),$theirs,$proc,$ratio,$ratio_proc" >> benches/results.csv
done
echo "ratio = trimesh job time / edgeflux end-to-end time (higher: edgeflux faster); edgeflux also writes the GLB"
