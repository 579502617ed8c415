// The property training relies on: the written images, depth, poses and calib agree. Warping the right
// image (or the next left frame) into the left view with the ground truth reproduces the left image,
// while a slightly wrong baseline or motion does not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "nb/data/depth_png.h"
#include "nb/data/kitti_sequence.h"
#include "nb/synth/synth_scene.h"
#include "nb/synth/synth_writer.h"
#include "support/test_data.h"

namespace nb::synth {
namespace {

double bilinear(const cv::Mat& grey, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double ax = x - x0, ay = y - y0;
  auto at = [&](int r, int c) { return static_cast<double>(grey.at<float>(r, c)); };
  return (1 - ay) * ((1 - ax) * at(y0, x0) + ax * at(y0, x0 + 1)) +
         ay * ((1 - ax) * at(y0 + 1, x0) + ax * at(y0 + 1, x0 + 1));
}

cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3);
  cv::transform(f, g, cv::Matx13f(1 / 3.f, 1 / 3.f, 1 / 3.f));
  return g;
}

// depth_2 of the left camera at `frame`, in metres.
cv::Mat depth_of(const KittiSequence& seq, size_t frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "/depth_2/%06zu.png", frame);
  return read_depth_png(seq.dir() + name);
}

struct WarpError {
  double mean_abs = 0;  // grey levels (0-255), over valid pixels
  double valid_fraction = 0;
};

// Warps `source` into the target view: target pixel -> 3-D point with the target depth -> T_source_target
// -> source pixel. Valid where the target has depth, the point lands inside the source image and the
// source depth at the 4 neighbours agrees within 2 % (not occluded, not on a depth edge).
WarpError warp_error(const cv::Mat& target, const cv::Mat& target_depth, const cv::Mat& source,
                     const cv::Mat& source_depth, const PinholeCamera& cam, const Pose& T_source_target) {
  const cv::Mat gt = grey(target), gs = grey(source);
  double sum = 0;
  long valid = 0;
  for (int v = 0; v < target.rows; ++v) {
    for (int u = 0; u < target.cols; ++u) {
      const double z = target_depth.at<float>(v, u);
      if (z <= 0) continue;
      const Eigen::Vector3d X =
          T_source_target * Eigen::Vector3d((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
      if (X.z() <= 0.1) continue;
      const double x = cam.fx * X.x() / X.z() + cam.cx, y = cam.fy * X.y() / X.z() + cam.cy;
      if (x < 0 || y < 0 || x >= source.cols - 1 || y >= source.rows - 1) continue;
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
      bool visible = true;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx)
          visible &= std::abs(source_depth.at<float>(y0 + dy, x0 + dx) - X.z()) < 0.02 * X.z();
      if (!visible) continue;
      sum += std::abs(bilinear(gs, x, y) - gt.at<float>(v, u));
      ++valid;
    }
  }
  return {valid ? sum / valid : 1e9, static_cast<double>(valid) / (target.rows * target.cols)};
}

class SynthConsistency : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    options_.width = 416;
    options_.height = 128;
    options_.frames = 6;
    options_.seed = 21;
    options_.min_speed = 8;  // a visible motion between frames
    options_.max_speed = 12;
    root_ = test::temp_dir("synth_consistency");
    generate_sequence(options_, root_, "00");
  }
  static SynthOptions options_;
  static std::string root_;
};
SynthOptions SynthConsistency::options_;
std::string SynthConsistency::root_;

TEST_F(SynthConsistency, RightImageWarpsOntoLeftWithGroundTruthDepthAndCalib) {
  const KittiSequence seq(root_, "00");
  const PinholeCamera cam = seq.camera(2);
  const Pose T_left_right = Pose(Eigen::Translation3d(seq.calib().offset(2) - seq.calib().offset(3)));
  const SynthScene scene(options_);
  for (size_t f : {0, 5}) {
    const cv::Mat left = seq.image(2, f), right = seq.image(3, f);
    const cv::Mat depth = depth_of(seq, f);
    cv::Mat right_render, right_depth;
    scene.render(f, 3, right_render, &right_depth);
    const double diff = cv::norm(right_render, right, cv::NORM_INF);
    EXPECT_EQ(diff, 0) << "the scene renders what the writer wrote";
    const WarpError good = warp_error(left, depth, right, right_depth, cam, T_left_right.inverse());
    EXPECT_GT(good.valid_fraction, 0.5);
    EXPECT_LT(good.mean_abs, 1.5) << "frame " << f;
    // A 10 % wrong baseline, and no warp at all, are clearly worse.
    Pose wrong = T_left_right.inverse();
    wrong.translation() *= 1.1;
    const WarpError bad = warp_error(left, depth, right, right_depth, cam, wrong);
    EXPECT_GT(bad.mean_abs, 2.5 * good.mean_abs) << "frame " << f;
    const WarpError none = warp_error(left, depth, right, right_depth, cam, Pose::Identity());
    EXPECT_GT(none.mean_abs, 4 * good.mean_abs) << "frame " << f;
  }
}

TEST_F(SynthConsistency, NextFrameWarpsOntoCurrentWithGroundTruthMotion) {
  const KittiSequence seq(root_, "00");
  const PinholeCamera cam = seq.camera(2);
  auto depth = [&](size_t f) { return depth_of(seq, f); };
  for (size_t f = 0; f + 1 < seq.size(); f += 2) {
    const Pose T_next_cur = seq.poses()[f + 1].inverse() * seq.poses()[f];
    ASSERT_GT(T_next_cur.translation().norm(), 0.7);
    const WarpError good = warp_error(seq.image(2, f), depth(f), seq.image(2, f + 1), depth(f + 1), cam, T_next_cur);
    EXPECT_GT(good.valid_fraction, 0.5);
    EXPECT_LT(good.mean_abs, 2.5) << "frame " << f;
    // The motion scaled by 0.8 (a scale error of a monocular estimate) is clearly worse.
    Pose wrong = T_next_cur;
    wrong.translation() *= 0.8;
    const WarpError bad = warp_error(seq.image(2, f), depth(f), seq.image(2, f + 1), depth(f + 1), cam, wrong);
    EXPECT_GT(bad.mean_abs, 2 * good.mean_abs) << "frame " << f;
  }
}

}  // namespace
}  // namespace nb::synth
