#include "backend/pose_graph/relative_pose_error.h"

#include "backend/pose_graph/pose_graph.h"
#include "backend/pose_graph/se3_jacobian.h"
#include "nb/geometry/so3.h"

namespace nb::posegraph {
namespace {

// e and the Jacobians from the pieces: E = Z^-1 T_i^-1 T_j with Z^-1 = (R_zi, t_zi).
Vec6 error_and_jacobians(const Eigen::Matrix3d& R_zi, const Eigen::Vector3d& t_zi, const Eigen::Matrix3d& R_i,
                         const Eigen::Vector3d& t_i, const Eigen::Matrix3d& R_j, const Eigen::Vector3d& t_j,
                         Mat6* J_i, Mat6* J_j) {
  const Eigen::Matrix3d R_ij = R_i.transpose() * R_j;          // T_i^-1 T_j
  const Eigen::Vector3d t_ij = R_i.transpose() * (t_j - t_i);
  Pose E = Pose::Identity();
  E.linear() = R_zi * R_ij;
  E.translation() = R_zi * t_ij + t_zi;
  const Vec6 e = se3::log(E);
  if (J_i || J_j) {
    const Mat6 Jr_inv = se3_right_jacobian_inverse(e);
    if (J_j) *J_j = Jr_inv;
    if (J_i) {
      // Ad of T_j^-1 T_i = (R_ij^T, -R_ij^T t_ij).
      const Eigen::Matrix3d R_ji = R_ij.transpose();
      const Eigen::Vector3d t_ji = -R_ji * t_ij;
      Mat6 Ad = Mat6::Zero();
      Ad.topLeftCorner<3, 3>() = R_ji;
      Ad.topRightCorner<3, 3>() = so3::hat(t_ji) * R_ji;
      Ad.bottomRightCorner<3, 3>() = R_ji;
      *J_i = -Jr_inv * Ad;
    }
  }
  return e;
}

}  // namespace

Vec6 relative_pose_error(const Pose& T_i_j, const Pose& T_w_i, const Pose& T_w_j, Mat6* J_i, Mat6* J_j) {
  const Pose Z_inv = T_i_j.inverse();
  return error_and_jacobians(Z_inv.linear(), Z_inv.translation(), T_w_i.linear(), T_w_i.translation(),
                             T_w_j.linear(), T_w_j.translation(), J_i, J_j);
}

double edge_chi2(const Edge& edge, const Pose& T_w_i, const Pose& T_w_j) {
  const Vec6 e = relative_pose_error(edge.T_i_j, T_w_i, T_w_j);
  return e.dot(edge.information * e);
}

double graph_chi2(const PoseGraph& graph) {
  double sum = 0;
  for (const Edge& e : graph.edges) sum += edge_chi2(e, graph.nodes.at(e.from), graph.nodes.at(e.to));
  return sum;
}

RelativePoseCost::RelativePoseCost(const Pose& T_i_j, const Mat6& whitening) : whitening_(whitening) {
  R_j_i_meas_ = T_i_j.linear().transpose();
  t_j_i_meas_ = -R_j_i_meas_ * T_i_j.translation();
}

bool RelativePoseCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> t_i(parameters[0]), t_j(parameters[1]);
  const Eigen::Matrix3d R_i = Eigen::Map<const Eigen::Quaterniond>(parameters[0] + 3).toRotationMatrix();
  const Eigen::Matrix3d R_j = Eigen::Map<const Eigen::Quaterniond>(parameters[1] + 3).toRotationMatrix();
  const bool want_i = jacobians && jacobians[0], want_j = jacobians && jacobians[1];
  Mat6 J_i, J_j;
  const Vec6 e = error_and_jacobians(R_j_i_meas_, t_j_i_meas_, R_i, t_i, R_j, t_j, want_i ? &J_i : nullptr,
                                     want_j ? &J_j : nullptr);
  Eigen::Map<Vec6> r(residuals);
  r = whitening_ * e;
  using Jac = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;
  if (want_i) {
    Eigen::Map<Jac> out(jacobians[0]);
    out.leftCols<6>() = whitening_ * J_i;
    out.col(6).setZero();
  }
  if (want_j) {
    Eigen::Map<Jac> out(jacobians[1]);
    out.leftCols<6>() = whitening_ * J_j;
    out.col(6).setZero();
  }
  return true;
}

}  // namespace nb::posegraph
