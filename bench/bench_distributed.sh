#!/usr/bin/env bash
# bench_distributed: training throughput (images/s) of nb_train with 1 and 2 local ranks on CPU (Gloo),
# on configs/synth.yaml's nets and a synthetic sequence, and the scaling efficiency against 1 rank.
# Images per step = ranks x batch x (window + 1 right image). Steps 1-2 are warm-up and not timed.
# Usage: bench/bench_distributed.sh [BUILD_DIR] [OUT_DIR] [STEPS]   (default build, /tmp/bench_distributed, 12)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}" out="${2:-/tmp/bench_distributed}" steps="${3:-12}"
mkdir -p "$out"
[ -d "$out/data/sequences/00" ] || "$build/nb/nb_synth" --out "$out/data" --seq 00 --frames 200 --seed 1 \
  --width 256 --height 64 > "$out/synth.log" 2>&1
port=$((20000 + RANDOM % 20000))

# run NAME RANKS THREADS: one timed run; prints "s_per_step images_per_s".
run() {
  local name="$1" ranks="$2" threads="$3" pids=()
  rm -rf "$out/$name"
  for ((r = 0; r < ranks; ++r)); do
    WORLD_SIZE=$ranks RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$port OMP_NUM_THREADS=$threads OMP_WAIT_POLICY=passive \
      "$build/train/nb_train" "$root/configs/synth.yaml" --set "data.root=$out/data" --set 'data.train_sequences=["00"]' \
      --set 'data.val_sequences=[]' --set 'data.select_sequences=[]' --set "out_dir=$out/$name" --set "optim.max_steps=$steps" --set log_every=1 \
      --set checkpoint_every=100000 --set max_minutes=0 --threads $threads > "$out/$name.rank$r.log" 2>&1 &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid" || { cat "$out/$name.rank0.log"; exit 1; }; done
  port=$((port + 1))
  /usr/bin/python3 - "$out/$name/log.jsonl" "$ranks" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if '"train"' in l]
ranks = int(sys.argv[2])
a, b = rows[1], rows[-1]  # from the end of step 2 to the last step
s_per_step = (b["minutes"] - a["minutes"]) * 60 / (b["step"] - a["step"])
print(f"{s_per_step:.3f} {ranks * 4 * 4 / s_per_step:.2f}")
PY
}

read -r s11 i11 < <(run r1_t1 1 1)
read -r s12 i12 < <(run r1_t2 1 2)
read -r s21 i21 < <(run r2_t1 2 1)
printf '%-28s %10s %10s %12s\n' "run (synth.yaml nets, b4)" "s/step" "images/s" "vs 1 rank x1"
printf '%-28s %10s %10s %12s\n' "1 rank x 1 thread" "$s11" "$i11" "1.00"
printf '%-28s %10s %10s %12s\n' "1 rank x 2 threads" "$s12" "$i12" "$(/usr/bin/python3 -c "print(f'{$i12/$i11:.2f}')")"
printf '%-28s %10s %10s %12s\n' "2 ranks x 1 thread (Gloo)" "$s21" "$i21" "$(/usr/bin/python3 -c "print(f'{$i21/$i11:.2f}')")"
echo "scaling efficiency of 2 ranks: $(/usr/bin/python3 -c "print(f'{100*$i21/(2*$i11):.0f}')") % of 2x one rank's images/s"
