#include "nb/geometry/quaternion.h"

#include <Eigen/Geometry>
#include <stdexcept>

namespace nb {

Eigen::Matrix3d quaternion_to_rotation(const Eigen::Vector4d& q_xyzw) {
  const double n = q_xyzw.norm();
  if (!(n > 1e-12)) throw std::invalid_argument("quaternion has zero norm");
  const Eigen::Quaterniond q(q_xyzw.w() / n, q_xyzw.x() / n, q_xyzw.y() / n, q_xyzw.z() / n);
  return q.toRotationMatrix();
}

Eigen::Vector4d rotation_to_quaternion(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  Eigen::Vector4d v(q.x(), q.y(), q.z(), q.w());
  return q.w() < 0 ? Eigen::Vector4d(-v) : v;
}

}  // namespace nb
