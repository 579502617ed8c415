#include "backend/pose_graph/se3_jacobian.h"

#include <cmath>

#include "nb/geometry/so3.h"

namespace nb::posegraph {
namespace {

// Q(rho, phi), the top-right block of the SE(3) left Jacobian (Barfoot, State Estimation, 7.86).
Eigen::Matrix3d q_block(const Eigen::Vector3d& rho, const Eigen::Vector3d& phi) {
  const Eigen::Matrix3d P = so3::hat(phi);
  const Eigen::Matrix3d X = so3::hat(rho);
  const double t2 = phi.squaredNorm();
  double a, b, c;  // the three angle-dependent coefficients, with their series below 1e-4 rad
  if (t2 < 1e-8) {
    a = 1.0 / 6.0 - t2 / 120.0;
    b = 1.0 / 24.0 - t2 / 720.0;
    c = 1.0 / 120.0 - t2 / 2520.0;
  } else {
    const double t = std::sqrt(t2);
    const double s = std::sin(t), co = std::cos(t);
    a = (t - s) / (t2 * t);
    b = (t2 + 2.0 * co - 2.0) / (2.0 * t2 * t2);
    c = (2.0 * t - 3.0 * s + t * co) / (2.0 * t2 * t2 * t);
  }
  const Eigen::Matrix3d PX = P * X, XP = X * P, PXP = PX * P;
  return 0.5 * X + a * (PX + XP + PXP) + b * (P * PX + XP * P - 3.0 * PXP) + c * (PXP * P + P * PXP);
}

}  // namespace

Mat6 se3_left_jacobian(const Vec6& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  const Eigen::Matrix3d J = so3::left_jacobian(phi);
  Mat6 out = Mat6::Zero();
  out.topLeftCorner<3, 3>() = J;
  out.topRightCorner<3, 3>() = q_block(rho, phi);
  out.bottomRightCorner<3, 3>() = J;
  return out;
}

Mat6 se3_left_jacobian_inverse(const Vec6& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  const Eigen::Matrix3d Ji = so3::left_jacobian_inverse(phi);
  Mat6 out = Mat6::Zero();
  out.topLeftCorner<3, 3>() = Ji;
  out.topRightCorner<3, 3>() = -Ji * q_block(rho, phi) * Ji;
  out.bottomRightCorner<3, 3>() = Ji;
  return out;
}

}  // namespace nb::posegraph
