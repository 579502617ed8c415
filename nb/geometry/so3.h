// SO(3) on Eigen: hat/vee, exponential and logarithm maps and the left Jacobian, accurate near 0 and pi.
#pragma once
#include <Eigen/Core>

namespace nb::so3 {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

Mat3 hat(const Vec3& w);
Vec3 vee(const Mat3& W);
// R = exp([w]x), w the rotation vector (axis * angle, angle in radians).
Mat3 exp(const Vec3& w);
// Rotation vector with angle in [0, pi]; stable for angles near 0 and near pi.
Vec3 log(const Mat3& R);
// Left Jacobian J_l(w) (so that exp(w + d) ~ exp(J_l(w) d) exp(w)) and its inverse.
Mat3 left_jacobian(const Vec3& w);
Mat3 left_jacobian_inverse(const Vec3& w);
// Angle of R in radians, in [0, pi], from the trace clamped to [-1, 1].
double angle(const Mat3& R);
// Nearest rotation (Frobenius) to a 3x3 matrix, by SVD.
Mat3 project_to_rotation(const Mat3& M);

}  // namespace nb::so3
