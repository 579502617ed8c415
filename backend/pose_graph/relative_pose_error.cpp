#include "backend/pose_graph/relative_pose_error.h"

#include "backend/pose_graph/pose_graph.h"
#include "backend/pose_graph/se3_jacobian.h"
#include "backend/pose_graph/se3_manifold.h"

namespace nb::posegraph {
namespace {

// relative_pose_error with the measurement already inverted: E = T_j_i_meas T_world_i^-1 T_world_j.
Vec6 error_and_jacobians(const Pose& T_j_i_meas, const Pose& T_world_i, const Pose& T_world_j, Mat6* J_i, Mat6* J_j) {
  const Eigen::Matrix3d& R_i = T_world_i.linear();
  Pose T_i_j = Pose::Identity();  // the estimate T_world_i^-1 T_world_j
  T_i_j.linear() = R_i.transpose() * T_world_j.linear();
  T_i_j.translation() = R_i.transpose() * (T_world_j.translation() - T_world_i.translation());
  Pose E = Pose::Identity();
  E.linear() = T_j_i_meas.linear() * T_i_j.linear();
  E.translation() = T_j_i_meas.linear() * T_i_j.translation() + T_j_i_meas.translation();
  const Vec6 e = se3::log(E);
  if (J_i || J_j) {
    const Mat6 Jr_inv = se3_right_jacobian_inverse(e);
    if (J_j) *J_j = Jr_inv;
    if (J_i) {
      Pose T_j_i = Pose::Identity();
      T_j_i.linear() = T_i_j.linear().transpose();
      T_j_i.translation() = -T_j_i.linear() * T_i_j.translation();
      *J_i = -Jr_inv * se3::adjoint(T_j_i);
    }
  }
  return e;
}

}  // namespace

Vec6 relative_pose_error(const Pose& T_i_j, const Pose& T_world_i, const Pose& T_world_j, Mat6* J_i, Mat6* J_j) {
  return error_and_jacobians(T_i_j.inverse(), T_world_i, T_world_j, J_i, J_j);
}

double edge_chi2(const Edge& edge, const Pose& T_world_i, const Pose& T_world_j) {
  const Vec6 e = relative_pose_error(edge.T_from_to, T_world_i, T_world_j);
  return e.dot(edge.information * e);
}

double graph_chi2(const PoseGraph& graph) {
  double sum = 0;
  for (const Edge& e : graph.edges) sum += edge_chi2(e, graph.nodes.at(e.from), graph.nodes.at(e.to));
  return sum;
}

RelativePoseCost::RelativePoseCost(const Pose& T_i_j, const Mat6& whitening)
    : T_j_i_meas_(T_i_j.inverse()), whitening_(whitening) {}

bool RelativePoseCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const bool want_i = jacobians && jacobians[0], want_j = jacobians && jacobians[1];
  Mat6 J_i, J_j;
  const Vec6 e = error_and_jacobians(T_j_i_meas_, parameters_to_pose(parameters[0]), parameters_to_pose(parameters[1]),
                                     want_i ? &J_i : nullptr, want_j ? &J_j : nullptr);
  Eigen::Map<Vec6> r(residuals);
  r = whitening_ * e;
  if (want_i) {
    Eigen::Map<AmbientToTangent> out(jacobians[0]);
    out = whitening_ * J_i * minus_jacobian(parameters[0]);
  }
  if (want_j) {
    Eigen::Map<AmbientToTangent> out(jacobians[1]);
    out = whitening_ * J_j * minus_jacobian(parameters[1]);
  }
  return true;
}

}  // namespace nb::posegraph
