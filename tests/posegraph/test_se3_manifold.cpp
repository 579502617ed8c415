// The SE(3) manifold: Plus is T exp(d), Minus inverts it, parameters keep a unit quaternion, and Ceres'
// own manifold invariants (including numerically differentiated Plus and Minus Jacobians) hold.
#include <ceres/manifold_test_utils.h>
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

TEST(Se3Manifold, SatisfiesCeresManifoldInvariants) {
  using namespace ceres;  // the invariant matchers and their Vector
  const Se3Manifold manifold;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto parameters = [](const Vec6& xi) {
    Vector p(kPoseAmbientSize);
    pose_to_parameters(nb::se3::exp(xi), p.data());
    return p;
  };
  for (int trial = 0; trial < 10; ++trial) {
    Vec6 a, b, d;
    for (int k = 0; k < 6; ++k) a[k] = 3 * u(rng), b[k] = 3 * u(rng), d[k] = u(rng);
    const Vector x = parameters(a), y = parameters(b), delta = d;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

}  // namespace
