#include "nb/geometry/euler.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace nb {

Eigen::Matrix3d euler_to_rotation(const Eigen::Vector3d& e) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(e.x(), Vector3d::UnitX()) * AngleAxisd(e.y(), Vector3d::UnitY()) *
          AngleAxisd(e.z(), Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Vector3d rotation_to_euler(const Eigen::Matrix3d& R) {
  // R = Rx Ry Rz gives R(0,2) = sin ry, R(1,2) = -sin rx cos ry, R(2,2) = cos rx cos ry,
  // R(0,1) = -cos ry sin rz, R(0,0) = cos ry cos rz.
  const double ry = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  if (std::abs(R(0, 2)) < 1.0 - 1e-12) {
    return {std::atan2(-R(1, 2), R(2, 2)), ry, std::atan2(-R(0, 1), R(0, 0))};
  }
  // Gimbal lock: only rx + sign * rz is observable; put it all in rx.
  return {std::atan2(R(2, 1), R(1, 1)), ry, 0.0};
}

}  // namespace nb
