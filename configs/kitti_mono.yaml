# SfMLearner-style monocular baseline: kitti.yaml without the stereo and the cycle losses (scale-free).
base: kitti.yaml
loss:
  stereo: 0.0
  cycle: 0.0
out_dir: runs/kitti_mono
