// SE(3) as a ceres::Manifold (Ceres >= 2.1) on 7 ambient numbers [tx ty tz qx qy qz qw], with the
// right perturbation T <- T exp(d), d = [rho; phi] as nb::se3::exp.
#pragma once
#include <ceres/manifold.h>

#include "nb/geometry/se3.h"

namespace nb::posegraph {

constexpr int kPoseAmbientSize = 7;
using AmbientToTangent = Eigen::Matrix<double, 6, kPoseAmbientSize, Eigen::RowMajor>;

void pose_to_parameters(const Pose& T, double* x);  // writes 7 numbers
Pose parameters_to_pose(const double* x);

// d Minus(y, x) / dy at y = x: [R^T 0; 0 2 [qw I - [qv]x, -qv]], a left inverse of the PlusJacobian
// [R 0; 0 (1/2) [qw I + [qv]x; -qv^T]] that is zero along the quaternion's norm. A cost whose
// Jacobian J_t is with respect to the tangent d writes J_t * minus_jacobian(x) as its ambient
// Jacobian: Ceres' J_ambient * PlusJacobian is then J_t, and it is the exact ambient Jacobian when the
// cost reads the pose with parameters_to_pose (which normalises the quaternion).
AmbientToTangent minus_jacobian(const double* x);

// Plus, Minus and their true Jacobians, so any cost with ambient Jacobians can share the blocks and
// ceres::GradientChecker applies.
class Se3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseAmbientSize; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  // y minus x = log(T_x^-1 T_y), the inverse of Plus.
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace nb::posegraph
