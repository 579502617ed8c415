#include "nb/synth/stereo_rig.h"

namespace nb::synth {

StereoRig StereoRig::kitti_like(int width, int height) {
  const PinholeCamera kitti{718.856, 718.856, 607.1928, 185.2157, 1241, 376};
  return {kitti.resized(width, height), 0.54};
}

Pose StereoRig::T_left_right() const {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(baseline, 0, 0);
  return T;
}

KittiCalib StereoRig::calib() const {
  KittiCalib calib;
  calib.width = camera.width;
  calib.height = camera.height;
  const Eigen::Matrix3d K = camera.K();
  for (int i = 0; i < 4; ++i) {
    calib.P[i].setZero();
    calib.P[i].leftCols<3>() = K;
    // Cameras 1 and 3 are the right camera: camera 0's origin lies at x = -baseline in their frame.
    if (i == 1 || i == 3) calib.P[i].col(3) = K * Eigen::Vector3d(-baseline, 0, 0);
  }
  return calib;
}

}  // namespace nb::synth
