// Euler angles of the pose net: e = (rx, ry, rz) in radians, R = Rx(rx) * Ry(ry) * Rz(rz)
// (the SfMLearner convention; rotations about the camera's x, y, z axes, applied z first).
#pragma once
#include <Eigen/Core>

namespace nb {

Eigen::Matrix3d euler_to_rotation(const Eigen::Vector3d& e);
// Inverse of euler_to_rotation with ry in [-pi/2, pi/2]; at gimbal lock (|ry| = pi/2) rz is set to 0.
Eigen::Vector3d rotation_to_euler(const Eigen::Matrix3d& R);

}  // namespace nb
