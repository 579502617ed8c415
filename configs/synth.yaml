# The synthetic stereo world (nb_synth), sized to learn within 30 minutes on 2 CPU cores: ResNet-18
# depth net, 256x64 input, 2 disparity scales, window N = 3, batch 4. Make the data first: five training
# routes, three loop and two open ones (the open ones added: the held-out open route 15-17 -> 11-16 %, README, nb_train):
#   nb_synth --out runs/synth --seq 00 --frames 600 --seed 1 --width 256 --height 64   (and 01, 02 with seeds 2, 3)
#   nb_synth --out runs/synth --seq 03 --frames 600 --seed 4 --route open --width 256 --height 64   (and 04 with seed 5)
#   nb_synth --out runs/synth --seq 06 --frames 400 --seed 7 --route loop --width 256 --height 64   (selection split)
#   nb_synth --out runs/synth --seq 07 --frames 300 --seed 10 --route open --width 256 --height 64  (selection split: the
#     first seed from 8 on whose mean speed, 0.66 m/frame, is within the training routes' 0.65-0.96; seed 6's open route,
#     0.58 m/frame, chose under-trained nets: README, nb_train)
#   nb_synth --out runs/synth --seq 10 --frames 300 --seed 11 --route open --width 256 --height 64   (held out)
#   nb_synth --out runs/synth --seq 11 --frames 400 --seed 12 --route loop --width 256 --height 64   (held out, turns)
# Train (from the repository root): nb_train configs/synth.yaml --threads 2. The result is runs/synth_train/best/:
# the nets of the validation with the lowest mean t_err on 06 and 07 (data.select_sequences; the held-out 10
# and 11 never choose it). Export it with nb_export --checkpoint runs/synth_train/best.
# Score the kept nets on both held-out sequences: nb_train configs/synth.yaml --validate --set 'data.val_sequences=["10","11"]'
#   --set out_dir=runs/synth_train/best
data:
  root: runs/synth
  train_sequences: ["00", "01", "02", "03", "04"]
  val_sequences: ["10"]
  select_sequences: ["06", "07"]   # validated too; their lowest mean t_err picks the kept checkpoint best/ ([]: none)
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
loss:
  ssim_weight: 0.25
  temporal: 1.0
  stereo: 1.0
  cycle: 0.1               # the paper's; 0 learned the speed better on two seeds (README, nb_train: the ablations)
  smoothness: 0.001
  min_reprojection: false
  automask: false
  full_resolution: true    # photometric terms at the input size (Monodepth2); false: per-scale image pyramid
  coarse_to_fine: [3, 2]          # temporal term at 1/8 (32x8), then 1/4: turns are learned at 1/8 and
  coarse_to_fine_ends: [0.3, 1.0] # lost again at the input size (README, nb_train)
  temporal_starts: 0.0     # > 0: the stereo term alone trains the depth net for this fraction of the steps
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
  ema_decay: 0.0           # > 0: the nets validated, kept and exported are a moving average of the weights;
                           # 0.995 was better at the last step on both seeds (README); off until the demo is re-run with it
  epochs: 100
  max_steps: 2000         # about what 30 minutes allow on 2 idle cores (README); max_minutes stops it in any case
device: auto
threads: 0
seed: 1
out_dir: runs/synth_train
checkpoint_every: 200
log_every: 10
validate_every: 100
max_minutes: 30
