// The synthetic stereo rig: KITTI-like intrinsics at any image size, cameras 2 (left) and 3 (right)
// 0.54 m apart, and its calib.txt. Camera 0 coincides with camera 2 (P0 = P2 = K[I|0]) and camera 1
// with camera 3 (P1 = P3 = K[I | (-fx b, 0, 0)]), so poses of "camera 0" are poses of the left camera.
#pragma once
#include "nb/data/kitti_calib.h"
#include "nb/data/pinhole_camera.h"
#include "nb/geometry/se3.h"

namespace nb::synth {

struct StereoRig {
  PinholeCamera camera;    // shared by both cameras (rectified)
  double baseline = 0.54;  // m, right camera at +baseline along the left camera's x axis

  // fx, fy, cx, cy of KITTI seq 00 (718.856, 718.856, 607.1928, 185.2157 at 1241x376) scaled to the size.
  static StereoRig kitti_like(int width, int height);
  // T_left_right: maps points of the right camera's frame into the left camera's frame.
  Pose T_left_right() const;
  KittiCalib calib() const;
};

}  // namespace nb::synth
