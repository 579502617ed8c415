// The edge error e = log(T_i_j^-1 T_world_i^-1 T_world_j) ([rho; phi] as nb::se3::log), its analytic
// Jacobians for right perturbations T <- T exp(d), and the whitened Ceres cost r = L^T e.
#pragma once
#include <ceres/sized_cost_function.h>

#include "nb/geometry/se3.h"

namespace nb::posegraph {

struct Edge;
struct PoseGraph;

// e and, when asked, de/dd_i and de/dd_j (6x6 each):
//   de/dd_j =  J_r^-1(e),  de/dd_i = -J_r^-1(e) Ad(T_world_j^-1 T_world_i).
Vec6 relative_pose_error(const Pose& T_i_j, const Pose& T_world_i, const Pose& T_world_j, Mat6* J_i = nullptr,
                         Mat6* J_j = nullptr);

// e^T Omega e of one edge and the sum over the graph (no 1/2: the GTSAM "chi2").
double edge_chi2(const Edge& edge, const Pose& T_world_i, const Pose& T_world_j);
double graph_chi2(const PoseGraph& graph);

// Residual L^T e on two Se3Manifold parameter blocks (7 numbers each), the same error as above. The
// quaternions are normalised, so the residual does not change along their norm and its ambient
// Jacobians are exactly L^T de/dd * minus_jacobian(x) (6x7); Ceres' product with the manifold's
// PlusJacobian gives back the tangent Jacobians L^T de/dd.
class RelativePoseCost final : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  RelativePoseCost(const Pose& T_i_j, const Mat6& whitening);  // whitening W = L^T
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Pose T_j_i_meas_;  // the measurement's inverse, T_i_j^-1, inverted once
  Mat6 whitening_;
};

}  // namespace nb::posegraph
