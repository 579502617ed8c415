# Tiny preset for tests and smoke runs: a short synthetic sequence at 128x64, ResNet-18, one scale.
#   nb_synth --out runs/tiny --seq 00 --frames 40 --seed 1 --width 128 --height 64
data:
  root: runs/tiny
  train_sequences: ["00"]
  val_sequences: ["00"]
  select_sequences: []
  width: 128
  height: 64
  window: 3
  depth_eval_frames: 4
model:
  encoder_depth: 18
  scales: 1
  min_depth: 0.5
  max_depth: 80.0
  initial_depth: 10.0
  pose_rotation_scale: 0.1
  pose_translation_scale: 1.0
loss:
  ssim_weight: 0.25
  cycle: 0.1
  cycle_scale_free: false  # the paper's form (ours: true, translations relative to the motions' length)
  smoothness: 0.001
loader:
  batch_size: 2
  workers: 1
  augment: false
  flip: false              # mirror half of the windows (balances left and right turns)
optim:
  lr: 1.0e-3
  lr_halve_every: 1.0
  epochs: 1
  max_steps: 60
device: cpu
seed: 1
out_dir: runs/tiny_train
checkpoint_every: 30
log_every: 10
validate_every: 0
max_minutes: 5
