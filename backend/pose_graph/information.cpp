#include "backend/pose_graph/information.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "backend/pose_graph/pose_graph.h"

namespace nb::posegraph {

bool is_positive_semidefinite(const Mat6& omega) {
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(0.5 * (omega + omega.transpose()), Eigen::EigenvaluesOnly);
  const Vec6 d = eig.eigenvalues();
  return d.minCoeff() >= -1e-12 * d.cwiseAbs().maxCoeff();
}

Mat6 project_to_psd(const Mat6& omega) {
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(0.5 * (omega + omega.transpose()));
  const Vec6 d = eig.eigenvalues().cwiseMax(0.0);
  return eig.eigenvectors() * d.asDiagonal() * eig.eigenvectors().transpose();
}

int project_information_to_psd(PoseGraph& graph) {
  int count = 0;
  for (Edge& e : graph.edges) {
    if (is_positive_semidefinite(e.information)) continue;
    e.information = project_to_psd(e.information);
    ++count;
  }
  return count;
}

Mat6 whitening_factor(const Mat6& omega) {
  const Mat6 sym = 0.5 * (omega + omega.transpose());
  const Eigen::LLT<Mat6> llt(sym);
  if (llt.info() == Eigen::Success) return llt.matrixU();  // U = L^T
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(sym);
  const Vec6 s = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * s.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace nb::posegraph
