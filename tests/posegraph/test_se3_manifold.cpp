// The SE(3) manifold: Plus is T exp(d), Minus inverts it, parameters keep a unit quaternion.
#include <gtest/gtest.h>

#include <random>

#include "backend/pose_graph/se3_manifold.h"

namespace {
using nb::Pose;
using nb::Vec6;
using namespace nb::posegraph;

TEST(Se3Manifold, PlusIsRightMultiplicationByExp) {
  const Se3Manifold m;
  Vec6 a, d;
  a << 1, -2, 3, 0.4, -0.2, 0.9;
  d << 0.3, 0.1, -0.5, -0.7, 0.2, 0.05;
  const Pose T = nb::se3::exp(a);
  double x[7], y[7];
  pose_to_parameters(T, x);
  m.Plus(x, d.data(), y);
  EXPECT_LT((parameters_to_pose(y).matrix() - (T * nb::se3::exp(d)).matrix()).norm(), 1e-12);
  EXPECT_NEAR(Eigen::Map<const Eigen::Vector4d>(y + 3).norm(), 1.0, 1e-15);
}

TEST(Se3Manifold, MinusInvertsPlus) {
  const Se3Manifold m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vec6 a, d;
    for (int k = 0; k < 6; ++k) a[k] = 3 * u(rng), d[k] = u(rng);
    double x[7], y[7];
    Vec6 back;
    pose_to_parameters(nb::se3::exp(a), x);
    m.Plus(x, d.data(), y);
    m.Minus(y, x, back.data());
    EXPECT_LT((back - d).norm(), 1e-10);
  }
}

TEST(Se3Manifold, LiftedJacobiansComposeToIdentity) {
  const Se3Manifold m;
  double x[7];
  pose_to_parameters(Pose::Identity(), x);
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> M;
  m.PlusJacobian(x, P.data());
  m.MinusJacobian(x, M.data());
  EXPECT_TRUE((M * P).isIdentity(0));
}

}  // namespace
