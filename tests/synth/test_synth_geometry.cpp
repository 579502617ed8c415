// The synthetic world's building blocks against independent references: box-filtered patterns against
// numerical integration, the grid ray caster against a brute-force test of every box, rendered depth
// against the ray-plane closed form, the stereo rig's calib against the rig.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nb/synth/noise.h"
#include "nb/synth/renderer.h"
#include "nb/synth/stereo_rig.h"
#include "nb/synth/world.h"

namespace nb::synth {
namespace {

// Numerical box filter of the periodic pulse [a, b] (period p) over [x - w/2, x + w/2].
double numeric_pulse(double x, double p, double a, double b, double w) {
  const int n = 20000;
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    const double t = x - 0.5 * w + (k + 0.5) * w / n;
    const double r = t - p * std::floor(t / p);
    sum += (r >= a && r < b) ? 1 : 0;
  }
  return sum / n;
}

TEST(SynthNoise, FilteredPeriodicPulseIsTheBoxFilteredPattern) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < 200; ++k) {
    const double p = 0.2 + 3 * U(rng), a = p * 0.5 * U(rng), b = a + (p - a) * U(rng), w = 0.01 + 2 * p * U(rng);
    const double x = -20 + 40 * U(rng);
    EXPECT_NEAR(filtered_periodic_pulse(static_cast<float>(x), static_cast<float>(p), static_cast<float>(a),
                                        static_cast<float>(b), static_cast<float>(w)),
                numeric_pulse(x, p, a, b, w), 2e-3)
        << "p " << p << " a " << a << " b " << b << " w " << w << " x " << x;
  }
  // A single pulse: half covered at its edge, fully inside, empty outside.
  EXPECT_NEAR(filtered_pulse(1.0f, 1.0f, 2.0f, 0.2f), 0.5f, 1e-6);
  EXPECT_NEAR(filtered_pulse(1.5f, 1.0f, 2.0f, 0.2f), 1.0f, 1e-6);
  EXPECT_NEAR(filtered_pulse(0.5f, 1.0f, 2.0f, 0.2f), 0.0f, 1e-6);
}

TEST(SynthNoise, FbmFadesToItsMeanWhenThePixelIsLargerThanTheDetail) {
  // Footprint beyond half the longest wavelength: every octave is filtered out.
  for (float x : {0.3f, 7.1f, -40.5f}) EXPECT_FLOAT_EQ(fbm(x, 2 * x, 11, 2.0f, 6, 1.5f), 0.5f);
  // With a tiny footprint the pattern varies and stays in [0, 1].
  float lo = 1, hi = 0;
  for (int k = 0; k < 1000; ++k) {
    const float v = fbm(0.37f * k, 0.11f * k, 11, 2.0f, 6, 1e-4f);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GE(lo, 0.0f);
  EXPECT_LE(hi, 1.0f);
  EXPECT_GT(hi - lo, 0.3f);
}

// Nearest hit over all boxes and the ground, by the slab method written independently here (doubles).
double brute_force_t(const World& world, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max) {
  double best = t_max;
  if (d.y() > 0) best = std::min(best, -o.y() / d.y());
  for (const Box& b : world.boxes()) {
    double t0 = 0, t1 = best;
    bool ok = true;
    for (int a = 0; a < 3 && ok; ++a) {
      double lo = (b.lo[a] - o[a]) / d[a], hi = (b.hi[a] - o[a]) / d[a];
      if (lo > hi) std::swap(lo, hi);
      t0 = std::max(t0, lo);
      t1 = std::min(t1, hi);
      ok = t0 <= t1;
    }
    if (ok && t0 > 0) best = std::min(best, t0);
  }
  return best;
}

TEST(SynthWorld, GridRayCastingFindsTheNearestOfAllBoxes) {
  const World world(7, -60, -60, 60, 60);
  ASSERT_GT(world.boxes().size(), 100u);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  int hits = 0;
  for (int k = 0; k < 3000; ++k) {
    // Rays from street level on the road grid in all directions (mostly horizontal, like a camera).
    const Eigen::Vector3d o(world.streets().street_x(0) + 1.5 * U(rng), -1.65 + 0.5 * U(rng), 60 * U(rng));
    const Eigen::Vector3d d = Eigen::Vector3d(U(rng), 0.3 * U(rng), U(rng)).normalized();
    const double expected = brute_force_t(world, o, d, 200);
    Hit hit;
    const bool found = world.intersect(o.cast<float>(), d.cast<float>(), 200, hit);
    if (expected < 200) {
      ASSERT_TRUE(found) << "ray " << k;
      EXPECT_NEAR(hit.t, expected, 1e-3 * (1 + expected)) << "ray " << k;
      ++hits;
    } else {
      EXPECT_FALSE(found) << "ray " << k << " t " << hit.t;
    }
  }
  EXPECT_GT(hits, 2000);
}

TEST(SynthRenderer, DepthOfTheGroundIsTheRayPlaneIntersection) {
  // Looking at the ground from 1.65 m with the camera pitched down: z = h / (y_n cos p + sin p) where
  // y_n = (v - cy) / fy. A world with no boxes in view: far from the generated region.
  const World world(7, 0, 0, 1, 1);
  const StereoRig rig = StereoRig::kitti_like(64, 48);
  const double pitch = 0.3, h = 1.65;
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();  // nose down
  T.translation() = Eigen::Vector3d(5000, -h, 5000);
  cv::Mat bgr, depth;
  RenderSettings settings;
  render_view(world, rig.camera, T, settings, bgr, &depth);
  int checked = 0;
  for (int v = 0; v < depth.rows; ++v) {
    const double yn = (v - rig.camera.cy) / rig.camera.fy;
    const double denom = yn * std::cos(pitch) + std::sin(pitch);
    for (int u = 0; u < depth.cols; ++u) {
      const double xn = (u - rig.camera.cx) / rig.camera.fx;
      if (denom <= 0 || h / denom * std::sqrt(xn * xn + yn * yn + 1) > 245) continue;  // beyond the draw distance
      EXPECT_NEAR(depth.at<float>(v, u), h / denom, 1e-3 * h / denom) << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 64 * 24);
}

TEST(SynthRig, CalibMatchesTheRig) {
  const StereoRig rig = StereoRig::kitti_like(1241, 376);
  EXPECT_DOUBLE_EQ(rig.camera.fx, 718.856);
  EXPECT_DOUBLE_EQ(rig.camera.cy, 185.2157);
  const KittiCalib calib = rig.calib();
  EXPECT_NEAR(calib.baseline(2, 3), 0.54, 1e-12);
  EXPECT_NEAR(calib.offset(2).norm(), 0, 1e-12);  // camera 0 = camera 2
  EXPECT_NEAR(calib.P[3](0, 3), -718.856 * 0.54, 1e-9);
  // A point at depth z projects with disparity fx b / z between P2 and P3.
  const Eigen::Vector4d X(1.0, 0.5, 12.0, 1.0);
  const Eigen::Vector3d l = calib.P[2] * X, r = calib.P[3] * X;
  EXPECT_NEAR(l.x() / l.z() - r.x() / r.z(), 718.856 * 0.54 / 12.0, 1e-9);
  // T_left_right maps the right camera's centre to (b, 0, 0) in the left frame.
  EXPECT_NEAR((rig.T_left_right() * Eigen::Vector3d::Zero() - Eigen::Vector3d(0.54, 0, 0)).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace nb::synth
