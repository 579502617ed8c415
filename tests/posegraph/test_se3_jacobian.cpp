// SE(3) left/right Jacobians against numerical derivatives of exp, at small and generic angles.
#include <gtest/gtest.h>

#include <random>

#include "backend/pose_graph/se3_jacobian.h"
#include "support/numerical_jacobian.h"

namespace {
using nb::Mat6;
using nb::Vec6;

Vec6 random_twist(std::mt19937& rng, double angle) {
  std::normal_distribution<double> n;
  Vec6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = n(rng);
  xi.tail<3>() = angle * xi.tail<3>().normalized();
  return xi;
}

// Column k of d/dd log(exp(xi + d) exp(xi)^-1) at d = 0, by central differences: J_l(xi).
Mat6 numeric_left_jacobian(const Vec6& xi) {
  const nb::Pose inv = nb::se3::exp(xi).inverse();
  return nb::test::numerical_jacobian<6>([&](const Vec6& d) { return nb::se3::log(nb::se3::exp(xi + d) * inv); });
}

TEST(Se3Jacobian, LeftJacobianMatchesNumericalDerivative) {
  std::mt19937 rng(3);
  for (double angle : {0.0, 1e-6, 1e-3, 0.3, 1.0, 2.5}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Vec6 xi = random_twist(rng, angle);
      EXPECT_LT((nb::posegraph::se3_left_jacobian(xi) - numeric_left_jacobian(xi)).norm(), 1e-7) << "angle " << angle;
    }
  }
}

TEST(Se3Jacobian, RightJacobianMatchesNumericalDerivative) {
  std::mt19937 rng(4);
  for (double angle : {1e-5, 0.7, 2.0}) {
    const Vec6 xi = random_twist(rng, angle);
    const nb::Pose inv = nb::se3::exp(xi).inverse();
    const Mat6 J =
        nb::test::numerical_jacobian<6>([&](const Vec6& d) { return nb::se3::log(inv * nb::se3::exp(xi + d)); });
    EXPECT_LT((nb::posegraph::se3_right_jacobian(xi) - J).norm(), 1e-7) << "angle " << angle;
  }
}

TEST(Se3Jacobian, InversesAreInverses) {
  std::mt19937 rng(5);
  for (double angle : {0.0, 1e-7, 1e-4, 0.5, 3.0}) {
    const Vec6 xi = random_twist(rng, angle);
    EXPECT_LT(
        (nb::posegraph::se3_left_jacobian(xi) * nb::posegraph::se3_left_jacobian_inverse(xi) - Mat6::Identity()).norm(),
        1e-10);
    EXPECT_LT((nb::posegraph::se3_right_jacobian(xi) * nb::posegraph::se3_right_jacobian_inverse(xi) - Mat6::Identity())
                  .norm(),
              1e-10);
  }
}

}  // namespace
