# The synthetic stereo world (nb_synth), sized to learn within 30 minutes on 2 CPU cores: ResNet-18
# depth net, 256x64 input, 2 disparity scales, window N = 3, batch 4. Make the data first: five training
# routes, three loop and two open ones (the open ones added: the held-out open route 15-17 -> 11-16 %, README, nb_train):
#   nb_synth --out runs/synth --seq 00 --frames 600 --seed 1 --width 256 --height 64   (and 01, 02 with seeds 2, 3)
#   nb_synth --out runs/synth --seq 03 --frames 600 --seed 4 --route open --width 256 --height 64   (and 04 with seed 5)
#   nb_synth --out runs/synth --seq 06 --frames 400 --seed 7 --route loop --width 256 --height 64   (only for a selection
#   nb_synth --out runs/synth --seq 07 --frames 300 --seed 10 --route open --width 256 --height 64   split, data.select_sequences)
#   nb_synth --out runs/synth --seq 10 --frames 300 --seed 11 --route open --width 256 --height 64   (held out)
#   nb_synth --out runs/synth --seq 11 --frames 400 --seed 12 --route loop --width 256 --height 64   (held out, turns)
# Train (from the repository root): nb_train configs/synth.yaml --threads 2. The result is runs/synth_train/: the weight
# average of the last step (optim.ema_decay; with it the last step was better than the 06 + 07 selection, README).
# Export it with nb_export --checkpoint runs/synth_train. Score it on both held-out sequences:
#   nb_train configs/synth.yaml --validate --set 'data.val_sequences=["10","11"]'
data:
  root: runs/synth
  train_sequences: ["00", "01", "02", "03", "04"]
  val_sequences: ["10"]
  select_sequences: []     # e.g. ["06", "07"]: validated too, their lowest mean t_err picks the kept checkpoint best/
  width: 256
  height: 64
  window: 3
  left_camera: 2
  right_camera: 3
  val_max_frames: 0
  depth_eval_frames: 20
  strides: [1]             # e.g. [1, 2]: windows of every other frame as well (README, nb_train)
  reverse: false           # windows reversed in time as well
model:
  encoder_depth: 18
  scales: 2
  min_depth: 0.5
  max_depth: 80.0
  pose_widths: [16, 32, 64, 128, 256, 256, 256]
  pose_rotation_scale: 0.1     # turns of ~4 deg/frame: with 0.01 the raw output must reach ~7 and did not in 400 steps
  initial_depth: 10.0
  pose_translation_scale: 1.0   # metric motions of ~0.7 m/frame from raw outputs of ~0.7, as the turns' at 0.1:
                                # under Adam 0.3 learned the speed ~2x slower (README, nb_train)
  pose_mirror_symmetric: true   # without it no turn is learned (see README, nb_train)
  pose_coordinates: false       # pixel x, y as two more pose-net input channels (README, nb_train)
loss:
  ssim_weight: 0.25
  temporal: 1.0
  stereo: 1.0
  cycle: 0.0               # the paper's 0.1 pulls every motion shorter; 0 learned the speed better on two seeds (README)
  cycle_scale_free: false  # true: the cycle's translations relative to its motions' length (no pull on the speed)
  smoothness: 0.001
  min_reprojection: false
  automask: false
  full_resolution: true    # photometric terms at the input size (Monodepth2); false: per-scale image pyramid
  coarse_to_fine: [3, 2]          # temporal term at 1/8 (32x8), then 1/4: turns are learned at 1/8 and
  coarse_to_fine_ends: [0.3, 1.0] # lost again at the input size (README, nb_train)
  temporal_starts: 0.0     # > 0: the stereo term alone trains the depth net for this fraction of the steps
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
  workers: 1
  prefetch: 4
  augment: true
  flip: false              # mirror half of the windows (balances left and right turns)
  brightness: 0.2
  contrast: 0.2
  saturation: 0.2
  hue: 0.05
optim:
  lr: 2.0e-4
  pose_lr_scale: 5.0      # the pose net's lr relative to lr: the loop route's error halves (README, nb_train)
  beta1: 0.9
  beta2: 0.999
  lr_halve_every: 0.34     # 2e-4, 1e-4, 5e-5: a calmer pose net at the end
  ema_decay: 0.995         # the nets validated, kept and exported are a moving average of the weights (~200 steps):
                           # better at the last step on both seeds and routes, and steadier (README, nb_train)
  epochs: 100
  max_steps: 2600         # 26 min on 2 idle cores; route 10 at 2000: 9.9 / 11.7 % (seeds 1, 2), at 2600: 8.7 / 8.0 % (README)
device: auto
threads: 0
seed: 1
out_dir: runs/synth_train
checkpoint_every: 200
log_every: 10
validate_every: 100
max_minutes: 30
