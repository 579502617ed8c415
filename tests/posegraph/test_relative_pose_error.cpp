// Edge error and its analytic Jacobians (and the Ceres cost through the manifold) against numerical
// derivatives of e(T_i exp(d_i), T_j exp(d_j)), and ceres::GradientChecker on the optimiser's cost.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>

#include "backend/pose_graph/information.h"
#include "backend/pose_graph/pose_graph.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "backend/pose_graph/se3_manifold.h"
#include "support/numerical_jacobian.h"

namespace {
using nb::Mat6;
using nb::Pose;
using nb::Vec6;
using namespace nb::posegraph;

Pose random_pose(std::mt19937& rng, double angle, double dist) {
  std::normal_distribution<double> n;
  Vec6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = n(rng);
  xi.head<3>() *= dist;
  xi.tail<3>() = angle * xi.tail<3>().normalized();
  return nb::se3::exp(xi);
}

// d e / d d_which by central differences.
Mat6 numeric(const Pose& Z, const Pose& Ti, const Pose& Tj, int which) {
  return nb::test::numerical_jacobian<6>([&](const Vec6& d) {
    const Pose p = nb::se3::exp(d);
    return which == 0 ? relative_pose_error(Z, Ti * p, Tj) : relative_pose_error(Z, Ti, Tj * p);
  });
}

TEST(RelativePoseError, ZeroForAConsistentMeasurement) {
  std::mt19937 rng(1);
  const Pose Ti = random_pose(rng, 1.0, 5), Tj = random_pose(rng, 2.0, 5);
  EXPECT_LT(relative_pose_error(nb::se3::between(Ti, Tj), Ti, Tj).norm(), 1e-12);
}

TEST(RelativePoseError, ErrorIsLogOfTheResidualTransform) {
  std::mt19937 rng(2);
  const Pose Z = random_pose(rng, 0.5, 2), Ti = random_pose(rng, 1.0, 5), Tj = random_pose(rng, 2.0, 5);
  const Vec6 e = relative_pose_error(Z, Ti, Tj);
  EXPECT_LT((nb::se3::exp(e).matrix() - (Z.inverse() * Ti.inverse() * Tj).matrix()).norm(), 1e-10);
}

TEST(RelativePoseError, AnalyticJacobiansMatchNumericalDerivatives) {
  std::mt19937 rng(3);
  // Small residuals (near the optimum) and large ones (a drifted start, angles up to ~2.5 rad).
  for (double noise : {1e-6, 0.05, 0.8, 2.5}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Pose Ti = random_pose(rng, 2.0, 10), Tj = random_pose(rng, 2.0, 10);
      const Pose Z = nb::se3::between(Ti, Tj) * random_pose(rng, noise, noise);
      Mat6 Ji, Jj;
      relative_pose_error(Z, Ti, Tj, &Ji, &Jj);
      EXPECT_LT((Ji - numeric(Z, Ti, Tj, 0)).norm(), 1e-6 * (1 + Ji.norm())) << "noise " << noise;
      EXPECT_LT((Jj - numeric(Z, Ti, Tj, 1)).norm(), 1e-6 * (1 + Jj.norm())) << "noise " << noise;
    }
  }
}

TEST(RelativePoseCost, ResidualIsWhitenedAndJacobiansWorkThroughTheManifold) {
  std::mt19937 rng(4);
  const Pose Ti = random_pose(rng, 1.5, 5), Tj = random_pose(rng, 0.7, 5);
  const Pose Z = nb::se3::between(Ti, Tj) * random_pose(rng, 0.3, 0.5);
  Mat6 A = Mat6::Random();
  const Mat6 omega = A * A.transpose() + Mat6::Identity();
  const RelativePoseCost cost(Z, whitening_factor(omega));

  double xi[7], xj[7];
  pose_to_parameters(Ti, xi);
  pose_to_parameters(Tj, xj);
  const double* params[2] = {xi, xj};
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> Ja, Jb;
  double* jac[2] = {Ja.data(), Jb.data()};
  Vec6 r;
  ASSERT_TRUE(cost.Evaluate(params, r.data(), jac));
  const Vec6 e = relative_pose_error(Z, Ti, Tj);
  EXPECT_NEAR(r.squaredNorm(), e.dot(omega * e), 1e-9 * e.dot(omega * e));

  // Ceres uses J_ambient * PlusJacobian: compare with differences of r(Plus(x, d)).
  const Se3Manifold manifold;
  auto tangent_jacobian = [&](const Eigen::Matrix<double, 6, 7, Eigen::RowMajor>& J, const double* x) {
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    manifold.PlusJacobian(x, P.data());
    return Mat6(J * P);
  };
  auto numeric_through_plus = [&](int block) {
    return nb::test::numerical_jacobian<6>([&](const Vec6& d) {
      double moved[7];
      manifold.Plus(block == 0 ? xi : xj, d.data(), moved);
      const double* p[2] = {block == 0 ? moved : xi, block == 0 ? xj : moved};
      Vec6 r_moved;
      cost.Evaluate(p, r_moved.data(), nullptr);
      return r_moved;
    });
  };
  const Mat6 Ja_tangent = tangent_jacobian(Ja, xi), Jb_tangent = tangent_jacobian(Jb, xj);
  EXPECT_LT((Ja_tangent - numeric_through_plus(0)).norm(), 1e-5 * (1 + Ja_tangent.norm()));
  EXPECT_LT((Jb_tangent - numeric_through_plus(1)).norm(), 1e-5 * (1 + Jb_tangent.norm()));
}

// RelativePoseCost is the only cost the optimiser builds: Ceres' own check (Ridders differences of the
// cost in the 7 ambient numbers, mapped by the manifold's PlusJacobian) at small and large errors.
TEST(RelativePoseCost, PassesCeresGradientChecker) {
  std::mt19937 rng(6);
  const Se3Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  for (double noise : {1e-3, 0.3, 2.0}) {
    const Pose Ti = random_pose(rng, 2.0, 10), Tj = random_pose(rng, 2.0, 10);
    const Pose Z = nb::se3::between(Ti, Tj) * random_pose(rng, noise, noise);
    std::uniform_real_distribution<double> U(-1, 1);
    const Mat6 A = Mat6::NullaryExpr([&] { return U(rng); });  // seeded, unlike Mat6::Random()
    const RelativePoseCost cost(Z, whitening_factor(A * A.transpose() + 0.1 * Mat6::Identity()));
    double xi[7], xj[7];
    pose_to_parameters(Ti, xi);
    pose_to_parameters(Tj, xj);
    const double* params[2] = {xi, xj};
    const ceres::GradientChecker checker(&cost, &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    // Relative precision 1e-5: Ridders' differences of residuals near 0 reach ~1e-6 relative error.
    EXPECT_TRUE(checker.Probe(params, 1e-5, &results)) << "noise " << noise << results.error_log;
  }
}

TEST(RelativePoseError, GraphChi2SumsEdgeQuadraticForms) {
  std::mt19937 rng(5);
  PoseGraph g;
  for (int k = 0; k < 3; ++k) g.nodes[k] = random_pose(rng, 1.0, 3);
  double expected = 0;
  for (int k = 0; k < 2; ++k) {
    Edge e;
    e.from = k;
    e.to = k + 1;
    e.T_from_to = random_pose(rng, 0.5, 1);
    e.information = Mat6::Identity() * (k + 2.0);
    const Vec6 err = relative_pose_error(e.T_from_to, g.nodes[k], g.nodes[k + 1]);
    expected += (k + 2.0) * err.squaredNorm();
    g.edges.push_back(e);
  }
  EXPECT_NEAR(graph_chi2(g), expected, 1e-9 * expected);
}

}  // namespace
