# The paper's setting (Li, Ushiku, Harada): ResNet-50 depth net, window N = 3, 416x128, batch 4,
# 30 epochs, Adam lr 1e-4 halved every 1/5 of all iterations, KITTI odometry 00-08 train, 09-10 test.
# Each key says whether it is the paper's ("paper"), ours where the paper is silent or differs ("ours"),
# or a switch of ours left off ("off: ours"); docs/paper.md has the element-by-element comparison.
# data.root is the folder holding sequences/ and poses/ of the KITTI odometry set (colour cameras 2, 3).
data:
  root: data/kitti
  train_sequences: ["00", "01", "02", "03", "04", "05", "06", "07", "08"]   # paper
  val_sequences: ["09", "10"]                                               # paper (its test split)
  select_sequences: []     # off: ours (a split choosing the kept checkpoint); the last step, as the paper
  width: 416               # paper
  height: 128              # paper
  window: 3                # paper (N = 3)
  left_camera: 2           # paper: KITTI's colour pair
  right_camera: 3          # paper: the stereo term's right frame
  val_max_frames: 0        # ours: 0 = whole sequences
  depth_eval_frames: 20    # ours: frames scored against depth_2/ where it exists
  strides: [1]             # paper: consecutive frames
model:
  encoder_depth: 50        # paper (ResNet-50)
  scales: 4                # ours: the paper states none (Monodepth2's 4)
  min_depth: 0.1           # ours: the paper states no depth range (Monodepth2's)
  max_depth: 100.0         # ours (Monodepth2's)
  initial_depth: 10.0      # ours: depth of the untrained net (disparity bias)
  pose_widths: [16, 32, 64, 128, 256, 256, 256]   # ours: SfMLearner's (1.66 M parameters), not the paper's ~168 k, which learned far worse here (docs/results/training.md)
  pose_rotation_scale: 0.01     # ours: SfMLearner's output scale (the paper states none)
  pose_translation_scale: 0.01  # ours: SfMLearner's output scale
  pose_mirror_symmetric: false  # off: ours (synth.yaml needs it to learn turns)
loss:
  ssim_weight: 0.25        # ours: the paper states no a in (1 - a) L1 + a SSIM
  temporal: 1.0            # paper: the photometric term over every window edge
  stereo: 1.0              # paper: the first frame's left-right term (metric scale); weight ours
  cycle: 0.1               # paper's term, our weight: the paper states none
  cycle_scale_free: false  # paper's form (true: ours, translations relative to the motions' length)
  smoothness: 0.001        # ours: edge-aware smoothness (Monodepth2's), not in the paper
  min_reprojection: false  # off: ours (Monodepth2's)
  automask: false          # off: ours (Monodepth2's)
  full_resolution: true    # ours: photometric terms at the input size (Monodepth2); the paper states none
  coarse_to_fine: []       # off: ours (synth.yaml: [3, 2]); the temporal term at the input size throughout
  coarse_to_fine_ends: []
  temporal_starts: 0.0     # paper: every term from the first step
  distill: 0.0             # off: ours (self-distillation; needs the refinement below)
refine:                    # paper: the pose net's edges as they are (synth.yaml refines them)
  method: direct
  levels: []
  iterations: 10
  brightness: true
  translation_step: 0.03
  rotation_step: 1.0e-3
loader:
  batch_size: 4            # paper
  workers: 2               # ours (loader threads)
  prefetch: 4              # ours
  augment: true            # ours: colour jitter of the nets' inputs (Monodepth2's), not in the paper
  flip: false              # off: ours
  brightness: 0.2          # ours (Monodepth2's jitter ranges)
  contrast: 0.2
  saturation: 0.2
  hue: 0.05
optim:
  lr: 1.0e-4               # paper
  pose_lr_scale: 1.0       # paper: one lr for both nets
  beta1: 0.9               # paper: Adam (its defaults)
  beta2: 0.999
  lr_halve_every: 0.2      # paper: halved every 1/5 of the iterations
  ema_decay: 0.0           # off: ours (the paper's last step's nets)
  epochs: 30               # paper
  max_steps: 0             # paper: 0 = epochs x batches per epoch
device: auto               # cpu | cuda | auto
threads: 0                 # torch threads; 0 = nb_train --threads
seed: 1
out_dir: runs/kitti
checkpoint_every: 1000
log_every: 20
validate_every: 0          # 0 = after every epoch
max_minutes: 0             # 0 = no wall-clock budget
