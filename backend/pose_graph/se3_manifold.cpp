#include "backend/pose_graph/se3_manifold.h"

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

bool Se3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Pose T = parameters_to_pose(x) * se3::exp(Eigen::Map<const Vec6>(delta));
  pose_to_parameters(T, x_plus_delta);
  return true;
}

bool Se3Manifold::PlusJacobian(const double*, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topRows<6>().setIdentity();
  return true;
}

bool Se3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vec6> d(y_minus_x);
  d = se3::log(parameters_to_pose(x).inverse() * parameters_to_pose(y));
  return true;
}

bool Se3Manifold::MinusJacobian(const double*, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.leftCols<6>().setIdentity();
  return true;
}

}  // namespace nb::posegraph
