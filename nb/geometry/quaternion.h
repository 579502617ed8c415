// Quaternion <-> rotation conversions in the (qx, qy, qz, qw) order of TUM and g2o files.
#pragma once
#include <Eigen/Core>

namespace nb {

// Normalises q; throws std::invalid_argument for a (near) zero quaternion.
Eigen::Matrix3d quaternion_to_rotation(const Eigen::Vector4d& q_xyzw);
// Unit quaternion with qw >= 0 (the canonical one of the pair +-q).
Eigen::Vector4d rotation_to_quaternion(const Eigen::Matrix3d& R);

}  // namespace nb
