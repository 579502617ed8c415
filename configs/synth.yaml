# The synthetic stereo world (nb_synth), sized to learn within 30 minutes on 2 CPU cores: ResNet-18 depth
# net, 256x64 input, 2 disparity scales, window N = 3, batch 4. Make the data first (docs/synth.md): three loop
# and two open training routes, a loop and an open route held out:
#   nb_synth --out runs/synth --seq 00 --frames 600 --seed 1 --width 256 --height 64   (and 01, 02 with seeds 2, 3)
#   nb_synth --out runs/synth --seq 03 --frames 600 --seed 4 --route open --width 256 --height 64   (and 04 with seed 5)
#   nb_synth --out runs/synth --seq 10 --frames 300 --seed 11 --route open --width 256 --height 64   (held out)
#   nb_synth --out runs/synth --seq 11 --frames 400 --seed 12 --route loop --width 256 --height 64   (held out, turns)
# Train (from the repository root): nb_train configs/synth.yaml --threads 2 -> runs/synth_train/; export it with
# nb_export --checkpoint runs/synth_train; score both held-out routes:
#   nb_train configs/synth.yaml --validate --set 'data.val_sequences=["10","11"]'
# Why each choice: docs/training.md; the measurements behind them: docs/results/training.md.
data:
  root: runs/synth
  train_sequences: ["00", "01", "02", "03", "04"]
  val_sequences: ["10"]
  select_sequences: []     # the weight average's last step is kept (it beat a selection split)
  width: 256
  height: 64
  window: 3
  left_camera: 2
  right_camera: 3
  val_max_frames: 0
  depth_eval_frames: 20
  strides: [1]             # consecutive frames, as the paper
model:
  encoder_depth: 18        # ResNet-18: the 30-minute budget on 2 cores
  scales: 2
  min_depth: 0.5
  max_depth: 80.0
  pose_widths: [16, 32, 64, 128, 256, 256, 256]   # SfMLearner's: the paper's ~168 k learned no motion in this budget
  pose_rotation_scale: 0.1      # turns of ~4 deg/frame within reach of raw outputs near 1
  initial_depth: 10.0
  pose_translation_scale: 1.0   # metric motions of ~0.7 m/frame from raw outputs near 1 (0.3 learned speed slower)
  pose_mirror_symmetric: true   # without it no turn is learned
loss:
  ssim_weight: 0.25
  temporal: 1.0
  stereo: 1.0
  cycle: 0.0               # the paper's form pulls every motion shorter; off learned the speed better
  cycle_scale_free: false  # true: the cycle's translations relative to its motions' length (no pull on the speed)
  smoothness: 0.001
  min_reprojection: false
  automask: false
  full_resolution: true    # photometric terms at the input size (Monodepth2)
  coarse_to_fine: [3, 2]          # temporal term at 1/8 (32x8), then 1/4: turns are learned at 1/8 and
  coarse_to_fine_ends: [0.3, 1.0] # lost again at the input size
  temporal_starts: 0.0
  distill: 0.0             # > 0: the pose net also pulled toward its edges refined as below (self-distillation)
refine:                    # test-time (nb_train --validate, nb_infer): the pose net's edges moved to the photometric
  method: direct           # minimum under the depth net's depth; direct: Levenberg-Marquardt per frame pair on
  levels: [2, 0]           # high-gradient pixels (docs/refinement.md); adam: the first, slow reference
  iterations: 10           # steps per level (direct stops early on a small step)
  brightness: true         # direct: affine brightness per frame pair (exposure changes)
  translation_step: 0.03   # adam only: metres, its first step (decays to 1/10)
  rotation_step: 1.0e-3    # adam only: radians
loader:
  batch_size: 4
  workers: 1               # one loader thread beside two torch threads on 2 cores
  prefetch: 4
  augment: true
  flip: false              # mirror half of the windows (balances left and right turns)
  brightness: 0.2
  contrast: 0.2
  saturation: 0.2
  hue: 0.05
optim:
  lr: 2.0e-4
  pose_lr_scale: 5.0       # the pose net's lr relative to lr: the loop route's error halved
  beta1: 0.9
  beta2: 0.999
  lr_halve_every: 0.34     # 2e-4, 1e-4, 5e-5: a calmer pose net at the end
  ema_decay: 0.995         # validate, keep and export a moving average of the weights (~200 steps): better and steadier
  epochs: 100
  max_steps: 2600          # about 26 minutes on 2 idle cores
device: auto
threads: 0
seed: 1
out_dir: runs/synth_train
checkpoint_every: 200
log_every: 10
validate_every: 100
max_minutes: 30
