// Motion probe fits against closed forms: exact lines, a prediction that ignores the truth, and
// trajectories whose speed is scaled or replaced by a constant.
#include <gtest/gtest.h>

#include <cmath>

#include "nb/base/error.h"
#include "nb/eval/motion_probe.h"
#include "nb/geometry/euler.h"

namespace {

TEST(LinearFit, ExactLineAndIgnoredTruth) {
  nb::LinearFit line, flat;
  for (int k = 0; k < 10; ++k) {
    line.add(k, 2.0 * k + 1.0);
    flat.add(k, 3.0);
  }
  EXPECT_NEAR(line.slope(), 2.0, 1e-12);
  EXPECT_NEAR(line.correlation(), 1.0, 1e-12);
  EXPECT_NEAR(line.mean_ratio(), (2.0 * 4.5 + 1.0) / 4.5, 1e-12);
  EXPECT_NEAR(flat.slope(), 0.0, 1e-12);
  EXPECT_EQ(flat.correlation(), 0.0);
  // Through the origin: y = 2x + 1 over x = 0..9 gives sum(xy) / sum(x^2) = (2*285 + 45) / 285.
  EXPECT_NEAR(line.slope_through_origin(), 615.0 / 285.0, 1e-12);
}

// A route with varying speed and turns: T_world_cam of frame k.
std::vector<nb::Pose> route(double speed_scale, bool constant_speed) {
  std::vector<nb::Pose> poses{nb::Pose::Identity()};
  for (int k = 1; k < 60; ++k) {
    nb::Pose step = nb::Pose::Identity();
    const double speed = constant_speed ? 0.8 : 0.5 + 0.6 * std::sin(0.3 * k) * std::sin(0.3 * k);
    step.translation() = Eigen::Vector3d(0, 0, speed_scale * speed);
    step.linear() = nb::euler_to_rotation(Eigen::Vector3d(0, 0.05 * std::cos(0.2 * k), 0));
    poses.push_back(poses.back() * step);
  }
  return poses;
}

TEST(MotionProbe, ScaledSpeedKeepsCorrelationConstantSpeedLosesIt) {
  const auto gt = route(1.0, false);
  const auto half = nb::motion_probe(gt, route(0.5, false));
  EXPECT_NEAR(half.forward.slope(), 0.5, 1e-9);
  EXPECT_NEAR(half.forward.correlation(), 1.0, 1e-9);
  EXPECT_NEAR(half.yaw.slope_through_origin(), 1.0, 1e-9);
  const auto constant = nb::motion_probe(gt, route(1.0, true));
  EXPECT_NEAR(constant.forward.slope(), 0.0, 1e-9);
  EXPECT_NEAR(constant.forward.mean_ratio(), 0.8 / (0.5 + 0.3), 0.05);  // sin^2 averages 1/2
  EXPECT_THROW(nb::motion_probe(gt, {}), nb::Error);
}

}  // namespace
