// SE(3) as a ceres::Manifold (Ceres >= 2.1) on 7 ambient numbers [tx ty tz qx qy qz qw], with the
// right perturbation T <- T exp(d), d = [rho; phi] as nb::se3::exp.
#pragma once
#include <ceres/manifold.h>

#include "nb/geometry/se3.h"

namespace nb::posegraph {

constexpr int kPoseAmbientSize = 7;

void pose_to_parameters(const Pose& T, double* x);  // writes 7 numbers
Pose parameters_to_pose(const double* x);

// PlusJacobian is the "lifted" 7x6 matrix [I6; 0], not d Plus / d delta: the cost functions that
// use this manifold (RelativePoseCost) write their Jacobian with respect to the tangent d into the
// first six ambient columns and zero into the last, so Ceres' product J_ambient * PlusJacobian is
// exactly the tangent Jacobian. This skips the quaternion chain rule; it is correct only with cost
// functions that follow the convention (and Ceres' check_gradients cannot be used with it).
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
