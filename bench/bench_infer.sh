#!/usr/bin/env bash
# bench_infer: nb_infer end to end on one sequence, frames/s per stage and in all, for each loop-edge
# source (crossed | pnp | both), batch and online. The paper's real-time figure is 40 frames/s (on its GPU).
# Usage: bench/bench_infer.sh MODEL_DIR DATA_ROOT SEQ VOCAB [BUILD_DIR] [OUT_DIR]   (threads: 2)
set -euo pipefail
[[ $# -ge 4 ]] || { sed -n 2,4p "$0"; exit 2; }
model="$1" data="$2" seq="$3" vocab="$4"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${5:-$root/build}" out="${6:-/tmp/bench_infer}"
rows=()
for mode in "crossed" "crossed --online" "pnp" "both"; do
  name="${mode// /_}"
  # shellcheck disable=SC2086
  "$build/infer/nb_infer" --model "$model" --data "$data" --seq "$seq" --vocab "$vocab" --threads 2 \
    --loops-config "$root/configs/loops.yaml" --loop-edges $mode --out "$out/$name" > "$out.$name.log" 2>&1 \
    || { cat "$out.$name.log"; exit 1; }
  rows+=("$out/$name/metrics.json")
done
/usr/bin/python3 - "${rows[@]}" <<'PY'
import json, sys
print(f"{'mode':<16}{'frames/s':>9}{'total s':>9}  loops edges  edge err m / deg  t_err odo->opt %   ATE odo->opt m"
      "   per stage s (frames/s)")
for path in sys.argv[1:]:
    m = json.load(open(path))
    t = m["timing_s"]
    n = m["frames_per_s"] * t["total"]
    stages = "  ".join(f"{k} {v:.1f} ({n / v:.0f})" for k, v in t.items() if k != "total" and v > 0)
    o, p = m["odometry"]["none"], m["optimised"]["none"]
    mode = path.split("/")[-2].replace("_", " ")
    L = m["loops"]
    print(f"{mode:<16}{m['frames_per_s']:>9.1f}{t['total']:>9.1f}  {L['accepted']:>5} {L['edges']:>5}"
          f"  {L['edge_median_trans_err_m']:7.3f} / {L['edge_median_rot_err_deg']:5.2f}"
          f"  {o['t_err_pct']:6.2f} -> {p['t_err_pct']:6.2f}  {o['ate_m']:7.2f} -> {p['ate_m']:7.2f}   {stages}")
PY
