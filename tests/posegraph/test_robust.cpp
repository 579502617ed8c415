// Robust kernels on |L^T e|^2 with the scale in units of |L^T e|, and the annealing schedule.
#include <gtest/gtest.h>

#include <cmath>

#include "backend/pose_graph/robust.h"
#include "nb/base/error.h"

namespace {
using namespace nb::posegraph;

double rho(RobustKernel k, double scale, double s) {
  double out[3];
  make_loss(k, scale)->Evaluate(s, out);
  return out[0];
}

TEST(Robust, HuberIsQuadraticInsideTheScaleAndLinearOutside) {
  const double a = 3.5;
  EXPECT_DOUBLE_EQ(rho(RobustKernel::huber, a, 4.0), 4.0);           // |r| = 2 < a
  EXPECT_DOUBLE_EQ(rho(RobustKernel::huber, a, 100.0), 2 * a * 10.0 - a * a);  // |r| = 10
}

TEST(Robust, CauchyIsTheLogKernel) {
  const double a = 2.0;
  EXPECT_NEAR(rho(RobustKernel::cauchy, a, 9.0), a * a * std::log1p(9.0 / (a * a)), 1e-12);
}

TEST(Robust, NoneHasNoLossAndNamesParse) {
  EXPECT_EQ(make_loss(RobustKernel::none, 1.0), nullptr);
  EXPECT_EQ(parse_robust_kernel("cauchy"), RobustKernel::cauchy);
  EXPECT_EQ(robust_kernel_name(parse_robust_kernel("huber")), "huber");
  EXPECT_EQ(parse_robust_on("all"), RobustOn::all);
  EXPECT_THROW(parse_robust_kernel("tukey"), nb::Error);
  EXPECT_THROW(make_loss(RobustKernel::huber, 0.0), nb::Error);
}

TEST(Robust, AnnealingGoesFromStartDownToTarget) {
  const std::vector<double> s = annealing_scales(1000.0, 3.5, 4.0);
  ASSERT_GE(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s.front(), 1000.0);
  EXPECT_DOUBLE_EQ(s.back(), 3.5);
  for (size_t k = 1; k + 1 < s.size(); ++k) EXPECT_DOUBLE_EQ(s[k], s[k - 1] / 4.0);
  EXPECT_GT(s[s.size() - 2], 3.5 * 4.0);  // no stage closer to the target than one factor
  EXPECT_EQ(annealing_scales(2.0, 3.5, 4.0), std::vector<double>{3.5});
}

}  // namespace
