# The paper's setting (Li, Ushiku, Harada): ResNet-50 depth net, window N = 3, 416x128, batch 4,
# 30 epochs, Adam lr 1e-4 halved every 1/5 of all iterations, KITTI odometry 00-08 train, 09-10 test.
# data.root is the folder holding sequences/ and poses/ of the KITTI odometry set (colour cameras 2, 3).
data:
  root: data/kitti
  train_sequences: ["00", "01", "02", "03", "04", "05", "06", "07", "08"]
  val_sequences: ["09", "10"]
  select_sequences: []     # a validation split choosing the kept checkpoint best/ (README, nb_train); none: the last step
  width: 416
  height: 128
  window: 3
  left_camera: 2
  right_camera: 3
  val_max_frames: 0        # 0 = whole sequences
  depth_eval_frames: 20    # frames scored against depth_2/ where it exists
  strides: [1]             # consecutive frames, as the paper
  reverse: false
model:
  encoder_depth: 50
  scales: 4
  min_depth: 0.1
  max_depth: 100.0
  initial_depth: 10.0     # depth of the untrained net (disparity bias)
  pose_widths: [16, 32, 64, 128, 256, 256, 256]   # SfMLearner's (1.66 M parameters), not the paper's ~168 k: synth_paper_pose_net.yaml's measured far worse (docs/results/training.md)
  pose_rotation_scale: 0.01
  pose_translation_scale: 0.01
  pose_mirror_symmetric: false  # the paper's net; synth.yaml needs true to learn turns (README, nb_train)
  pose_coordinates: false       # the paper's net: no pixel-coordinate input channels (README, nb_train)
loss:
  ssim_weight: 0.25        # a in (1 - a) L1 + a (1 - SSIM) / 2
  temporal: 1.0
  stereo: 1.0
  cycle: 0.1
  cycle_scale_free: false  # the paper's form (ours: true, translations relative to the motions' length)
  smoothness: 0.001
  min_reprojection: false
  automask: false
  full_resolution: true    # photometric terms at the input size (Monodepth2); false: per-scale image pyramid
  coarse_to_fine: []       # the paper's: temporal term at the input size throughout (synth.yaml: [3, 2])
  coarse_to_fine_ends: []
  temporal_starts: 0.0     # every term from the first step
  distill: 0.0             # ours, not the paper's: > 0 pulls the pose net toward its refined edges (no refinement here)
refine:                    # the paper's inference: the pose net's edges as they are (synth.yaml refines them)
  method: direct
  levels: []
  iterations: 10
  brightness: true
  translation_step: 0.03
  rotation_step: 1.0e-3
loader:
  batch_size: 4
  workers: 2
  prefetch: 4
  augment: true
  flip: false              # mirror half of the windows (balances left and right turns)
  brightness: 0.2
  contrast: 0.2
  saturation: 0.2
  hue: 0.05
optim:
  lr: 1.0e-4
  pose_lr_scale: 1.0       # one lr for both nets, as the paper
  beta1: 0.9
  beta2: 0.999
  lr_halve_every: 0.2
  ema_decay: 0.0           # the last step's nets, as the paper (> 0: a moving average of the weights)
  epochs: 30
  max_steps: 0             # 0 = epochs x batches per epoch
device: auto               # cpu | cuda | auto
threads: 0                 # torch threads; 0 = nb_train --threads
seed: 1
out_dir: runs/kitti
checkpoint_every: 1000
log_every: 20
validate_every: 0          # 0 = after every epoch
max_minutes: 0             # 0 = no wall-clock budget
