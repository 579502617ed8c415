# Ablation of the paper: kitti.yaml without the pose cycle-consistency loss.
base: kitti.yaml
loss:
  cycle: 0.0
out_dir: runs/kitti_nocycle
