// Realism knobs against their definitions: vignetting's r^2 fall-off, the noise's standard deviation,
// a bounded and smooth exposure drift, and moving cars that drive at 5-12 m/s and show in the depth.
#include <gtest/gtest.h>

#include <cmath>

#include "nb/synth/camera_effects.h"
#include "nb/synth/synth_scene.h"

namespace nb::synth {
namespace {

TEST(SynthEffects, VignettingFallsOffWithRadiusSquared) {
  cv::Mat img(41, 61, CV_8UC3, cv::Scalar(200, 200, 200));
  CameraEffects e;
  e.vignetting = 0.3;
  apply_camera_effects(img, e, 1, 0, 2);
  EXPECT_EQ(img.at<cv::Vec3b>(20, 30)[0], 200);                   // centre untouched
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0)[1], std::lround(200 * 0.7));  // corner: r = 1
  const double r2 = (15.0 * 15.0) / (30.0 * 30.0 + 20.0 * 20.0);  // 15 px right of the centre
  EXPECT_EQ(img.at<cv::Vec3b>(20, 45)[2], std::lround(200 * (1 - 0.3 * r2)));
}

TEST(SynthEffects, NoiseHasTheRequestedStandardDeviationAndDiffersPerCamera) {
  cv::Mat a(200, 200, CV_8UC3, cv::Scalar(128, 128, 128)), b = a.clone();
  CameraEffects e;
  e.noise = 4;
  apply_camera_effects(a, e, 7, 3, 2);
  apply_camera_effects(b, e, 7, 3, 3);
  cv::Mat d;
  a.convertTo(d, CV_64F);
  cv::Scalar mean, std;
  cv::meanStdDev(d.reshape(1), mean, std);
  EXPECT_NEAR(mean[0], 128, 0.1);
  EXPECT_NEAR(std[0], 4, 0.15);  // rounding adds 1/12 to the variance: sqrt(16 + 0.083) = 4.01
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0);
}

TEST(SynthEffects, ExposureDriftIsBoundedAndSmooth) {
  CameraEffects e;
  e.exposure = 0.2;
  double lo = 10, hi = 0;
  for (int f = 0; f < 2000; ++f) {
    const double g = exposure_gain(e, 3, f);
    lo = std::min(lo, g);
    hi = std::max(hi, g);
    if (f > 0) {
      EXPECT_LT(std::abs(g - exposure_gain(e, 3, f - 1)), 0.02) << f;
    }
  }
  EXPECT_GE(lo, 0.8);
  EXPECT_LE(hi, 1.2);
  EXPECT_GT(hi - lo, 0.1);  // it does drift
  e.exposure = 0;
  EXPECT_EQ(exposure_gain(e, 3, 17), 1.0);
}

TEST(SynthEffects, MovingCarsDriveAtTheirSpeedAndShowInDepth) {
  SynthOptions o;
  o.width = 160;
  o.height = 48;
  o.frames = 30;
  o.seed = 2;
  o.moving_objects = 12;
  const SynthScene scene(o);
  const std::vector<Box> a = scene.moving_boxes(10), b = scene.moving_boxes(11);
  ASSERT_FALSE(a.empty());
  int moved = 0;
  for (const Box& box : a) {
    // The same car (same texture seed) one frame later: 0.5-1.2 m further unless it wrapped around.
    for (const Box& next : b) {
      if (next.seed != box.seed) continue;
      const double step = (next.lo - box.lo).cast<double>().norm();
      if (step < 50) {
        EXPECT_GE(step, 0.5 - 1e-4);
        EXPECT_LE(step, 1.2 + 1e-4);
        ++moved;
      }
    }
  }
  EXPECT_GT(moved, 0);
  // Depth with and without the cars differs somewhere in the sequence, never where the static depth is
  // nearer (cars only occlude).
  SynthOptions still = o;
  still.moving_objects = 0;
  const SynthScene empty(still);
  size_t changed = 0;
  for (size_t f = 0; f < scene.frames(); f += 3) {
    cv::Mat img, z_cars, z_static;
    scene.render(f, 2, img, &z_cars);
    empty.render(f, 2, img, &z_static);
    for (int r = 0; r < z_cars.rows; ++r)
      for (int c = 0; c < z_cars.cols; ++c) {
        const float zc = z_cars.at<float>(r, c), zs = z_static.at<float>(r, c);
        if (zc == zs) continue;
        ++changed;
        EXPECT_TRUE(zs == 0 || zc < zs) << f << " " << r << "," << c;
      }
  }
  EXPECT_GT(changed, 0u);
}

}  // namespace
}  // namespace nb::synth
