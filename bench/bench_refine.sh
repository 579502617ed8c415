#!/usr/bin/env bash
# bench_refine: the test-time pose refinement's methods side by side on held-out sequences, with nb_infer as a
# user runs it (odometry only, no loop closing): the pose net alone (--refine off), the first refinement
# (Adam through autograd, the reference: levels 2 1 0, 20 steps each, as synth.yaml had it), direct alignment
# of every window pair (Levenberg-Marquardt per frame pair, levels 2 0, at most 10 steps each, every frame's
# depth in float32) and key-frame tracking (nb_infer's default: the same alignment of each frame to its
# key-frame, a key-frame every 4 frames, the depth net in bfloat16 where the CPU has it), whatever the export
# says. frames/s: nb_infer's own (after the model load) and end to end (process wall time).
# Usage: bench/bench_refine.sh MODEL_DIR DATA_ROOT SEQS [BUILD_DIR] [OUT_DIR] [METHODS]
#        SEQS: comma-separated, e.g. 09,10; METHODS: default "off adam direct keyframes" (also
#        direct_nobrightness, keyframes_float32, keyframes_nobrightness, keyframes_motion (key-frames at
#        4.5 m or 15 deg of the pose net's motion), keyframes_motion_fine (3.5 m or 10 deg)); threads: 2.
set -euo pipefail
[[ $# -ge 3 ]] || { sed -n 2,7p "$0"; exit 2; }
model="$1" data="$2" seqs="$3"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${4:-$root/build}" out="${5:-/tmp/bench_refine}" methods="${6:-off adam direct keyframes}"
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
direct="--refine direct --refine-levels 2 0 --refine-iterations 10"
declare -A args=([off]="--refine off" [adam]="--refine adam --refine-levels 2 1 0 --refine-iterations 20"
                 [direct]="$direct --refine-brightness on --keyframes 0 --depth-precision float32"
                 [direct_nobrightness]="$direct --refine-brightness off --keyframes 0 --depth-precision float32"
                 [keyframes]="$direct --refine-brightness on --keyframes 4"
                 [keyframes_float32]="$direct --refine-brightness on --keyframes 4 --depth-precision float32"
                 [keyframes_nobrightness]="$direct --refine-brightness off --keyframes 4"
                 [keyframes_motion]="$direct --refine-brightness on --keyframe-distance 4.5 --keyframe-angle 15"
                 [keyframes_motion_fine]="$direct --refine-brightness on --keyframe-distance 3.5 --keyframe-angle 10")
rows=()
for seq in ${seqs//,/ }; do
  for method in $methods; do
    dir="$out/$seq/$method"
    mkdir -p "$dir"
    start=$(date +%s.%N)
    [[ -n "${args[$method]:-}" ]] || { echo "bench_refine: unknown method $method" >&2; exit 2; }
    # shellcheck disable=SC2086
    "$build/infer/nb_infer" --model "$model" --data "$data" --seq "$seq" --threads 2 ${args[$method]} \
      --out "$dir" > "$dir.log" 2>&1 || { cat "$dir.log"; exit 1; }
    end=$(date +%s.%N)
    echo "$start $end" > "$dir/wall_s.txt"
    rows+=("$dir")
  done
done
/usr/bin/python3 - "${rows[@]}" <<'PY'
import json, sys
print(f"{'seq':<5}{'method':<20}{'frames':>7}{'frames/s':>10}{'end to end':>11}  {'t_err %':>8}{'r_err':>7}"
      f"{'7dof t_err %':>13}{'scale':>7}  stages s")
for d in sys.argv[1:]:
    m = json.load(open(d + "/metrics.json"))
    start, end = map(float, open(d + "/wall_s.txt").read().split())
    wall = end - start
    t = m["timing_s"]
    n = round(m["frames_per_s"] * t["total"])
    o, s = m["odometry"]["none"], m["odometry"]["7dof"]
    stages = "  ".join(f"{k} {v:.1f}" for k, v in t.items() if k != "total" and v > 0.05)
    seq, method = d.split("/")[-2:]
    print(f"{seq:<5}{method:<20}{n:>7}{m['frames_per_s']:>10.1f}{n / wall:>11.1f}  {o['t_err_pct']:>8.2f}"
          f"{o['r_err_deg_per_100m']:>7.2f}{s['t_err_pct']:>13.2f}{s.get('scale', float('nan')):>7.3f}  {stages}")
PY
