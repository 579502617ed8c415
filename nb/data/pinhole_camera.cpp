#include "nb/data/pinhole_camera.h"

namespace nb {

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

PinholeCamera PinholeCamera::resized(int w, int h) const {
  const double sx = static_cast<double>(w) / width, sy = static_cast<double>(h) / height;
  return {fx * sx, fy * sy, cx * sx, cy * sy, w, h};
}

}  // namespace nb
