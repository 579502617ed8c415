// KITTI odometry calib.txt: projection matrices P0..P3 (3x4, rectified), and the stereo rig of the
// colour cameras 2 (left) and 3 (right) that the system uses.
#pragma once
#include <array>
#include <string>

#include <Eigen/Core>

#include "nb/data/pinhole_camera.h"

namespace nb {

struct KittiCalib {
  std::array<Eigen::Matrix<double, 3, 4>, 4> P;  // P_i = K [I | t_i], t_i: camera 0 origin in camera i's frame
  int width = 0, height = 0;                     // image size the calib belongs to

  // Intrinsics of camera i (all rectified cameras share K in KITTI).
  PinholeCamera camera(int i) const;
  // t_i = K^-1 P_i(:, 3): the offset of camera i from camera 0 (x mostly; real files also have
  // small y, z parts, so P2's 4th column is not just fx * tx).
  Eigen::Vector3d offset(int i) const;
  // Distance between the optical centres of cameras i and j (0.54 m for 2-3 in the real rig, ~0.532 from P2/P3).
  double baseline(int i = 2, int j = 3) const;
};

// Reads P0..P3 (other lines such as Tr are ignored). The image size is not in the file: pass it.
// Each P must be finite and of the form K [I | t] with fx, fy > 0; errors (also a P given twice) name
// the file and line.
KittiCalib read_kitti_calib(const std::string& path, int width, int height);
// Writes P0..P3 in KITTI's format, atomically.
void write_kitti_calib(const std::string& path, const KittiCalib& calib);

}  // namespace nb
