// KITTI metrics against closed-form answers and the real ground truth of 00-10.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "nb/base/error.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"

namespace {

// n frames along z, 1 m apart; est scaled by s.
std::vector<nb::Pose> straight_line(int n, double s = 1.0) {
  std::vector<nb::Pose> poses(n, nb::Pose::Identity());
  for (int i = 0; i < n; ++i) poses[i].translation() = Eigen::Vector3d(0, 0, s * i);
  return poses;
}

// Closed form on the unit-step line: a segment of length L from `first` ends at first + L + 1 (the
// first frame whose distance *exceeds* L), so every segment's chord is L + 1 and
// |t_E| = |1 - s| (L + 1); averaging over the segments that fit.
double expected_scale_t_err_pct(int n, double s) {
  double sum = 0;
  int count = 0;
  for (int first = 0; first < n; first += 10)
    for (int L = 100; L <= 800; L += 100)
      if (first + L + 1 <= n - 1) {
        sum += std::abs(1 - s) * (L + 1.0) / L;
        ++count;
      }
  return 100 * sum / count;
}

TEST(OdometryMetrics, KnownScaleErrorGivesKnownTranslationError) {
  const int n = 1500;
  for (double s : {0.5, 0.9, 1.1, 2.0}) {
    const nb::OdometryMetrics m = nb::evaluate_odometry(straight_line(n), straight_line(n, s));
    EXPECT_NEAR(m.t_err_pct, expected_scale_t_err_pct(n, s), 1e-9) << "scale " << s;
    EXPECT_NEAR(m.r_err_deg_per_100m, 0, 1e-12);
    EXPECT_NEAR(m.rpe_trans_m, std::abs(1 - s), 1e-12);  // 1 m steps
    // ATE: positions differ by |1 - s| i, RMSE sqrt(mean i^2).
    double sq = 0;
    for (int i = 0; i < n; ++i) sq += std::pow((1 - s) * i, 2);
    EXPECT_NEAR(m.ate_m, std::sqrt(sq / n), 1e-6);
    // Scale alignment (and 7-DoF) recover 1 / s and remove the error.
    for (auto a : {nb::Alignment::scale, nb::Alignment::seven_dof}) {
      nb::MetricOptions o;
      o.align = a;
      const nb::OdometryMetrics ma = nb::evaluate_odometry(straight_line(n), straight_line(n, s), o);
      EXPECT_NEAR(ma.scale, 1 / s, 1e-9);
      EXPECT_NEAR(ma.t_err_pct, 0, 1e-7);
      EXPECT_NEAR(ma.ate_m, 0, 1e-7);
    }
  }
}

TEST(OdometryMetrics, KnownRotationDriftGivesKnownRotationError) {
  // Same positions, heading turning by w per frame: E's angle over a segment is w (L + 1).
  const int n = 1000;
  const double w = 1e-4;
  std::vector<nb::Pose> est = straight_line(n);
  for (int i = 0; i < n; ++i) est[i].linear() = Eigen::AngleAxisd(w * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const nb::OdometryMetrics m = nb::evaluate_odometry(straight_line(n), est);
  double sum = 0;
  int count = 0;
  for (int first = 0; first < n; first += 10)
    for (int L = 100; L <= 800; L += 100)
      if (first + L + 1 <= n - 1) {
        sum += w * (L + 1.0) / L;
        ++count;
      }
  EXPECT_EQ(static_cast<int>(m.segments.size()), count);
  EXPECT_NEAR(m.r_err_deg_per_100m, sum / count * 180 / M_PI * 100, 1e-7);
  EXPECT_NEAR(m.rpe_rot_deg, w * 180 / M_PI, 1e-9);
}

// The path distance of frame 1 is 100 + 1e-6 m: above 100 in double, exactly 100 in float (whose
// spacing there is 7.6e-6). So the 100 m segment from frame 0 ends at frame 1 in double
// (kitti-odom-eval, the aligned modes) and at frame 2 in float (the devkit, no alignment). Positions
// agree and only est's rotations are off (theta_1 at frame 1, theta_2 at frame 2), so every alignment
// is the identity and the segment's error is the rotation of the frame that ends it.
TEST(OdometryMetrics, DevkitModeEndsSegmentsOnFloatDistancesAlignedModesOnDouble) {
  std::vector<nb::Pose> gt(4, nb::Pose::Identity());
  gt[1].translation() << 100 + 1e-6, 0, 0;
  gt[2].translation() << 100 + 1e-6, 50, 0;
  gt[3].translation() << 100, 50, 30;  // off the plane: a unique alignment
  ASSERT_EQ(static_cast<float>(100 + 1e-6), 100.0f);
  const double theta_1 = 0.01, theta_2 = 0.03;
  std::vector<nb::Pose> est = gt;
  est[1].linear() = Eigen::AngleAxisd(theta_1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  est[2].linear() = Eigen::AngleAxisd(theta_2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (auto a : {nb::Alignment::none, nb::Alignment::scale, nb::Alignment::six_dof, nb::Alignment::seven_dof}) {
    nb::MetricOptions o;
    o.align = a;
    o.lengths = {100};
    const nb::OdometryMetrics m = nb::evaluate_odometry(gt, est, o);
    ASSERT_EQ(m.segments.size(), 1u) << nb::alignment_name(a);
    const double theta = a == nb::Alignment::none ? theta_2 : theta_1;
    EXPECT_NEAR(m.r_err_deg_per_100m, theta / 100 * 180 / M_PI * 100, 1e-7) << nb::alignment_name(a);
    EXPECT_NEAR(m.t_err_pct, 0, 1e-7) << nb::alignment_name(a);
  }
}

TEST(OdometryMetrics, RealGroundTruthAgainstItselfIsZeroForAll11Sequences) {
  NB_REQUIRE_SHARED_DATA();
  const size_t frames[] = {4541, 1101, 4661, 801, 271, 2761, 1101, 1101, 4071, 1591, 1201};
  for (int s = 0; s <= 10; ++s) {
    char name[32];
    std::snprintf(name, sizeof(name), "kitti/poses/%02d.txt", s);
    const auto gt = nb::read_kitti_poses(nb::test::shared_data(name));
    ASSERT_EQ(gt.size(), frames[s]) << name;
    for (auto a : {nb::Alignment::none, nb::Alignment::seven_dof}) {
      nb::MetricOptions o;
      o.align = a;
      const nb::OdometryMetrics m = nb::evaluate_odometry(gt, gt, o);
      EXPECT_GT(m.segments.size(), 10u) << name;
      EXPECT_NEAR(m.t_err_pct, 0, 1e-9) << name;
      EXPECT_NEAR(m.r_err_deg_per_100m, 0, 1e-4) << name;
      EXPECT_NEAR(m.ate_m, 0, 1e-6) << name;
      EXPECT_NEAR(m.scale, 1, 1e-9) << name;
    }
  }
}

TEST(OdometryMetrics, ShorterResultIsEvaluatedOnItsFramesOnly) {
  NB_REQUIRE_SHARED_DATA();
  const auto gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt"));
  // A perturbed estimate, cut to 60% of the frames as a crashed run would leave it.
  std::vector<nb::Pose> est(gt.size() * 6 / 10);
  est[0] = gt[0];
  for (size_t i = 1; i < est.size(); ++i) {
    nb::Pose rel = gt[i - 1].inverse() * gt[i];
    rel.translation() *= 1.03;
    est[i] = est[i - 1] * rel;
  }
  const nb::OdometryMetrics m = nb::evaluate_odometry(gt, est);
  const std::vector<nb::Pose> gt_prefix(gt.begin(), gt.begin() + est.size());
  const nb::OdometryMetrics ref = nb::evaluate_odometry(gt_prefix, est);
  EXPECT_EQ(m.frames, est.size());
  EXPECT_EQ(m.segments.size(), ref.segments.size());
  EXPECT_GT(m.segments.size(), 0u);
  EXPECT_NEAR(m.t_err_pct, ref.t_err_pct, 1e-12);
  EXPECT_GT(m.t_err_pct, 2.0);  // the 3% scale error shows
}

TEST(OdometryMetrics, IndexedResultWithMissingFramesSkipsSegmentsWithoutBothEnds) {
  const auto gt = straight_line(600);
  std::vector<nb::Pose> est;
  std::vector<long> frames;
  for (long i = 0; i < 600; ++i)
    if (i < 200 || i > 210) {  // frames 200-210 missing
      est.push_back(gt[i]);
      frames.push_back(i);
    }
  const nb::OdometryMetrics m = nb::evaluate_odometry(gt, est, frames);
  for (const auto& s : m.segments) {
    const size_t last = s.first_frame + static_cast<size_t>(s.length_m) + 1;
    EXPECT_FALSE(s.first_frame >= 200 && s.first_frame <= 210);
    EXPECT_FALSE(last >= 200 && last <= 210);
  }
  // 100 m segments start at 0, 10, ..., 490 (50) and end 101 frames later; without both ends go
  // those starting at 200 and 210 and the one ending in 200..210 (starting at 100): 47 remain.
  size_t n100 = 0;
  for (const auto& s : m.segments) n100 += s.length_m == 100;
  EXPECT_EQ(n100, 47u);
  EXPECT_THROW(nb::evaluate_odometry(gt, std::vector<nb::Pose>{}), nb::Error);
  EXPECT_THROW(nb::evaluate_odometry(gt, {gt[0]}, {long(gt.size())}), nb::Error);
}

TEST(OdometryMetrics, EvoApeAndPathRpe) {
  // A rigidly moved copy has zero APE after SE(3) alignment; RPE pairs by path every 50 m.
  const auto gt = straight_line(500);
  nb::Pose offset = nb::Pose::Identity();
  offset.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  offset.translation() << 5, -3, 2;
  std::vector<nb::Pose> est;
  for (const auto& T : gt) est.push_back(offset * T);
  nb::MetricOptions o;
  o.rpe_delta_m = 50;
  const nb::OdometryMetrics m = nb::evaluate_odometry(gt, est, o);
  EXPECT_NEAR(m.ape_trans_rmse_m, 0, 1e-8);
  EXPECT_EQ(m.rpe_delta_pairs, 8u);  // kept frames 50, 100, ..., 450: 9 frames, 8 pairs
  EXPECT_NEAR(m.rpe_delta_trans_rmse_m, 0, 1e-8);
}

std::string run_capture(const std::string& args, int* status) {
  const std::string out = nb::test::temp_dir("nb_eval_cli") + "/out.txt";
  *status = std::system((std::string(NB_BINARY_DIR) + "/nb/nb_eval " + args + " > " + out + " 2>&1").c_str());
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(NbEvalCli, BadInputGivesClearErrorAndNonZeroExit) {
  NB_REQUIRE_SHARED_DATA();
  const std::string dir = nb::test::temp_dir("nb_eval_bad");
  std::ofstream(dir + "/bad.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n";
  int status = 0;
  const std::string gt = nb::test::shared_data("kitti/poses/04.txt");
  std::string out = run_capture("--gt " + gt + " --est " + dir + "/bad.txt", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("nb_eval: error: " + dir + "/bad.txt:2: expected 12 numbers"), std::string::npos) << out;
  out = run_capture("--gt " + gt + " --est " + dir + "/none.txt", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("cannot open " + dir + "/none.txt"), std::string::npos) << out;
  out = run_capture("--gt " + gt + " --est " + gt + " --json " + dir + "/m.json --plot " + dir, &status);
  EXPECT_EQ(status, 0) << out;
  std::ifstream json(dir + "/m.json");
  std::stringstream ss;
  ss << json.rdbuf();
  for (const char* key : {"\"t_err_pct\"", "\"r_err_deg_per_100m\"", "\"ate_m\"", "\"rpe_trans_m\"", "\"rpe_rot_deg\"",
                          "\"segments\"", "\"scale\"", "\"align\""})
    EXPECT_NE(ss.str().find(key), std::string::npos) << key;
  EXPECT_TRUE(std::filesystem::exists(dir + "/04_top.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/04_errors.png"));
}

}  // namespace
