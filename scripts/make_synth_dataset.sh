#!/usr/bin/env bash
# Synthetic KITTI-layout dataset from fixed seeds: training sequences (open and loop routes alternating)
# and held-out test sequences 09 and 10 (loop routes, revisits in both directions), plus splits/.
# Usage: scripts/make_synth_dataset.sh OUT [--train N] [--train-frames F] [--test-frames F]
#        [--width W] [--height H] [--bin PATH/nb_synth] [-- extra nb_synth options, e.g. --noise 1]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
[[ $# -ge 1 ]] || { sed -n 2,5p "$0"; exit 2; }
out="$1"; shift
train=6; train_frames=1000; test_frames=1200; width=416; height=128; bin=""
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --train) train="$2"; shift 2 ;;
    --train-frames) train_frames="$2"; shift 2 ;;
    --test-frames) test_frames="$2"; shift 2 ;;
    --width) width="$2"; shift 2 ;;
    --height) height="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "make_synth_dataset.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
(( train >= 1 && train <= 9 )) || { echo "make_synth_dataset.sh: --train must be 1..9 (09 and 10 are the test sequences)" >&2; exit 2; }
if [[ -z "$bin" ]]; then
  for candidate in "$root"/build/nb/nb_synth "$root"/build-*/nb/nb_synth; do
    [[ -x "$candidate" ]] && { bin="$candidate"; break; }
  done
fi
[[ -x "$bin" ]] || { echo "make_synth_dataset.sh: nb_synth not found; build it or pass --bin" >&2; exit 1; }

mkdir -p "$out/splits"
: > "$out/splits/train.txt.tmp"
for ((k = 0; k < train; ++k)); do
  seq=$(printf "%02d" "$k")
  route=$([[ $((k % 2)) -eq 0 ]] && echo open || echo loop)
  "$bin" --out "$out" --seq "$seq" --frames "$train_frames" --width "$width" --height "$height" \
    --seed $((101 + k)) --route "$route" "${extra[@]}"
  echo "$seq" >> "$out/splits/train.txt.tmp"
done
for seq in 09 10; do
  "$bin" --out "$out" --seq "$seq" --frames "$test_frames" --width "$width" --height "$height" \
    --seed $((900 + 10#$seq)) --route loop "${extra[@]}"
done
mv "$out/splits/train.txt.tmp" "$out/splits/train.txt"
printf "09\n10\n" > "$out/splits/test.txt"
echo "dataset in $out: train $(tr '\n' ' ' < "$out/splits/train.txt"), test 09 10"
