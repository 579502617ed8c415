// PSD projection of information matrices and the whitening factor (W^T W = Omega).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "backend/pose_graph/information.h"
#include "backend/pose_graph/pose_graph.h"

namespace {
using nb::Mat6;
using nb::Vec6;
using namespace nb::posegraph;

Mat6 random_rotation(int seed) {
  std::srand(seed);
  return Eigen::HouseholderQR<Mat6>(Mat6::Random()).householderQ();
}

TEST(Information, ProjectionClampsNegativeEigenvalues) {
  const Mat6 V = random_rotation(1);
  Vec6 d;
  d << 5, 3, 1, 0.5, -2, -6e6;  // cubicle-like: one hugely negative eigenvalue
  const Mat6 omega = V * d.asDiagonal() * V.transpose();
  EXPECT_FALSE(is_positive_semidefinite(omega));
  const Mat6 p = project_to_psd(omega);
  Vec6 expected = d.cwiseMax(0.0);
  const Mat6 want = V * expected.asDiagonal() * V.transpose();
  EXPECT_LT((p - want).norm(), 1e-6);  // relative to |omega| ~ 6e6
  EXPECT_TRUE(is_positive_semidefinite(p));
}

TEST(Information, PositiveDefiniteMatricesAreKept) {
  const Mat6 V = random_rotation(2);
  Vec6 d;
  d << 400, 400, 99, 10, 10, 1.5e-9;  // parking-garage-like smallest eigenvalue
  const Mat6 omega = V * d.asDiagonal() * V.transpose();
  EXPECT_TRUE(is_positive_semidefinite(omega));
  EXPECT_LT((project_to_psd(omega) - omega).norm(), 1e-9);
}

TEST(Information, WhiteningIsTheCholeskyFactorForPositiveDefinite) {
  const Mat6 A = Mat6::Random();
  const Mat6 omega = A * A.transpose() + 0.1 * Mat6::Identity();
  const Mat6 W = whitening_factor(omega);
  EXPECT_LT((W.transpose() * W - omega).norm(), 1e-10 * omega.norm());
  EXPECT_TRUE(W.isUpperTriangular(1e-14));  // L^T of omega = L L^T
  const Vec6 e = Vec6::Random();
  EXPECT_NEAR((W * e).squaredNorm(), e.dot(omega * e), 1e-10 * e.dot(omega * e));
}

TEST(Information, WhiteningOfASingularPsdMatrix) {
  const Mat6 V = random_rotation(3);
  Vec6 d;
  d << 4, 2, 1, 0, 0, 0;
  const Mat6 omega = V * d.asDiagonal() * V.transpose();
  const Mat6 W = whitening_factor(omega);
  EXPECT_LT((W.transpose() * W - omega).norm(), 1e-10);
}

TEST(Information, GraphProjectionCounts) {
  PoseGraph g;
  g.nodes[0] = g.nodes[1] = nb::Pose::Identity();
  Edge good, bad;
  good.from = bad.from = 0;
  good.to = bad.to = 1;
  bad.information(0, 5) = bad.information(5, 0) = 3.0;  // [[1 3],[3 1]] has eigenvalue -2
  g.edges = {good, bad, bad};
  EXPECT_EQ(project_information_to_psd(g), 2);
  EXPECT_EQ(project_information_to_psd(g), 0);
  EXPECT_TRUE(g.edges[0].information.isIdentity(0));
}

}  // namespace
