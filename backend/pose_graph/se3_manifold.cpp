#include "backend/pose_graph/se3_manifold.h"

#include "nb/geometry/so3.h"

namespace nb::posegraph {

void pose_to_parameters(const Pose& T, double* x) {
  const Eigen::Quaterniond q(T.linear());
  Eigen::Map<Eigen::Vector3d> t(x);
  Eigen::Map<Eigen::Quaterniond> q_out(x + 3);
  t = T.translation();
  q_out = q.normalized();
}

Pose parameters_to_pose(const double* x) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::Map<const Eigen::Quaterniond>(x + 3).normalized().toRotationMatrix();
  T.translation() = Eigen::Map<const Eigen::Vector3d>(x);
  return T;
}

AmbientToTangent minus_jacobian(const double* x) {
  const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
  AmbientToTangent M = AmbientToTangent::Zero();
  M.topLeftCorner<3, 3>() = q.toRotationMatrix().transpose();
  M.block<3, 3>(3, 3) = 2 * (q.w() * Eigen::Matrix3d::Identity() - so3::hat(q.vec()));
  M.block<3, 1>(3, 6) = -2 * q.vec();
  return M;
}

bool Se3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Pose T = parameters_to_pose(x) * se3::exp(Eigen::Map<const Vec6>(delta));
  pose_to_parameters(T, x_plus_delta);
  return true;
}

// At delta = 0: t' = t + R rho, q' = q (x) [phi / 2; 1].
bool Se3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
  Eigen::Map<Eigen::Matrix<double, kPoseAmbientSize, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>() = q.toRotationMatrix();
  J.block<3, 3>(3, 3) = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + so3::hat(q.vec()));
  J.block<1, 3>(6, 3) = -0.5 * q.vec().transpose();
  return true;
}

bool Se3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vec6> d(y_minus_x);
  d = se3::log(parameters_to_pose(x).inverse() * parameters_to_pose(y));
  return true;
}

bool Se3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<AmbientToTangent> M(jacobian);
  M = minus_jacobian(x);
  return true;
}

}  // namespace nb::posegraph
