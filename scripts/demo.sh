#!/usr/bin/env bash
# The main job on the embedded synthetic world: set-up + build, a synthetic KITTI-layout dataset,
# an ORB vocabulary, training from scratch (configs/synth.yaml), export of the nets as TorchScript
# (OUT/model), then odometry + loop closing + global pose graph with the exported models on a held-out
# sequence with loops (OUT/infer), evaluated with the KITTI metrics.
# Usage: scripts/demo.sh [out-dir]   (default out/demo). NB_DEMO_MINUTES: training budget (default 11 min of
# training; the whole demo takes about 15 minutes on 2 idle cores after the build).
# Re-running resumes: the dataset and vocabulary are kept, training continues from its checkpoint.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/out/demo}"
minutes="${NB_DEMO_MINUTES:-11}"
# OpenMP threads that sleep instead of spinning between ops: the loader workers' spinning crowds out
# training once threads outnumber cores (README, nb_prepare: tiny.yaml 0.24 min with it, 0.48-0.60 without).
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
build="$root/build"
"$root/scripts/setup.sh" "$build"
mkdir -p "$out"

data="$out/data"
if [[ ! -f "$data/splits/test.txt" ]]; then
  echo "== synthetic dataset -> $data"
  "$root/scripts/make_synth_dataset.sh" "$data" --train 3 --train-frames 600 --test-frames 800 --bin "$build/nb/nb_synth"
fi

vocab="$out/vocab.bin"
if [[ ! -f "$vocab" ]]; then
  echo "== ORB vocabulary -> $vocab"
  "$build/backend/nb_vocab" --sequences "$data/sequences/00" "$data/sequences/01" "$data/sequences/02" \
    --k 10 --L 5 --stride 2 --out "$vocab"
fi

train="$out/train"
echo "== training (configs/synth.yaml, $minutes min budget) -> $train"
resume=()
[[ -f "$train/checkpoint.pt" ]] && resume=(--resume)
# The dataset's own training sequences (the preset names those of its header's dataset); it has no
# selection split, so the demo exports the last checkpoint. Its budget ends near step 1100: the schedule
# (lr halvings, coarse-to-fine phases) stays laid over 2000 steps, as the demo's README figures were measured.
train_seqs=$(sed 's/.*/"&"/' "$data/splits/train.txt" | paste -sd, -)
"$build/train/nb_train" "$root/configs/synth.yaml" --set "data.root=$data" --set "data.train_sequences=[$train_seqs]" \
  --set 'data.select_sequences=[]' --set optim.max_steps=2000 --set "out_dir=$train" --set "max_minutes=$minutes" "${resume[@]}"

echo "== export (TorchScript) -> $out/model"
# The edge sigmas of the refined edges nb_infer uses (synth.yaml's refine section), on part of the training
# routes (~40 s).
"$build/train/nb_export" --checkpoint "$train" --out "$out/model" --calibrate --calibration-frames 200 --calibration-loops 20

echo "== odometry + loop closing + pose graph on held-out sequence 09 -> $out/infer"
"$build/infer/nb_infer" --model "$out/model" --data "$data" --seq 09 --vocab "$vocab" \
  --loops-config "$root/configs/loops.yaml" --online --out "$out/infer"

echo "== KITTI metrics and plots -> $out/plots_*"
for traj in odometry optimised; do
  mkdir -p "$out/eval_$traj"
  cp "$out/infer/$traj.txt" "$out/eval_$traj/09.txt"
  "$build/nb/nb_eval" --gt-dir "$data/poses" --est-dir "$out/eval_$traj" --seqs 09 --align 7dof \
    --json "$out/metrics_$traj.json" --plot "$out/plots_$traj"
done
echo "demo done: $out (model/, infer/metrics.json, infer/top_view.png, plots_*/)"
