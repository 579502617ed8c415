// A generated sequence as the rest of the system sees it: KITTI layout the foundation's reader loads,
// poses that nb_eval scores as perfect against themselves, depth in KITTI's PNG convention,
// byte-identical output for a seed, routes with the promised speeds and revisits.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "nb/data/depth_png.h"
#include "nb/data/kitti_sequence.h"
#include "nb/eval/loop_truth.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "nb/synth/synth_scene.h"
#include "nb/synth/synth_writer.h"
#include "support/test_data.h"

namespace nb::synth {
namespace {
namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

SynthOptions small(int frames, uint64_t seed) {
  SynthOptions o;
  o.width = 96;
  o.height = 32;
  o.frames = frames;
  o.seed = seed;
  return o;
}

TEST(SynthSequence, WritesKittiLayoutThatTheReaderLoads) {
  const std::string root = test::temp_dir("synth_layout");
  SynthOptions o = small(12, 4);
  o.width = 120;
  o.height = 40;
  o.write_grey = true;
  const SequenceInfo info = generate_sequence(o, root, "07");
  EXPECT_EQ(info.frames, 12u);
  const KittiSequence seq(root, "07");
  ASSERT_EQ(seq.size(), 12u);
  EXPECT_EQ(seq.width(), 120);
  EXPECT_EQ(seq.height(), 40);
  EXPECT_NEAR(seq.times()[11], 1.1, 1e-9);
  EXPECT_NEAR(seq.calib().baseline(2, 3), 0.54, 1e-9);
  EXPECT_NEAR(seq.camera(2).fx, 718.856 * 120 / 1241, 1e-6);
  ASSERT_TRUE(seq.has_poses());
  EXPECT_TRUE(seq.poses()[0].isApprox(Pose::Identity(), 1e-12));
  EXPECT_EQ(seq.available_frames(2).size(), 12u);
  EXPECT_EQ(seq.available_frames(3).size(), 12u);
  const cv::Mat img = seq.image(3, 11);
  EXPECT_EQ(img.cols, 120);
  EXPECT_EQ(img.type(), CV_8UC3);
  // Camera 0 is the grey left camera: the same image as camera 2 converted to grey.
  cv::Mat grey2;
  cv::cvtColor(seq.image(2, 11), grey2, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(seq.image(0, 11, false), grey2, cv::NORM_INF), 0);
  EXPECT_EQ(seq.available_frames(1).size(), 12u);
  const cv::Mat depth = read_depth_png(seq.dir() + "/depth_2/000011.png");
  EXPECT_EQ(depth.size(), img.size());
  EXPECT_TRUE(fs::exists(root + "/loops/07.txt"));
  EXPECT_TRUE(fs::exists(root + "/loops/07_opposite.txt"));
  // The poses file is the scene's route seen from the first camera.
  const SynthScene scene(o);
  const std::vector<Pose> expected = scene.kitti_poses();
  for (size_t f = 0; f < 12; ++f) EXPECT_TRUE(seq.poses()[f].isApprox(expected[f], 1e-8));
  // Ground truth against itself is perfect for the odometry metrics.
  const OdometryMetrics m = evaluate_odometry(seq.poses(), seq.poses());
  EXPECT_NEAR(m.ate_m, 0, 1e-9);
  EXPECT_NEAR(m.rpe_trans_m, 0, 1e-9);
  EXPECT_NEAR(m.rpe_rot_deg, 0, 1e-5);  // acos near 1 resolves ~1e-6 deg
}

TEST(SynthSequence, DepthPngFollowsKittiConvention) {
  cv::Mat z = (cv::Mat_<float>(1, 5) << 0.0f, 1.0f, 12.3456f, 255.99f, 300.0f);
  const cv::Mat png = depth_to_png16(z);
  EXPECT_EQ(png.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(png.at<uint16_t>(0, 1), 256);
  EXPECT_EQ(png.at<uint16_t>(0, 2), static_cast<uint16_t>(std::lround(12.3456 * 256)));
  EXPECT_EQ(png.at<uint16_t>(0, 3), 65533);
  EXPECT_EQ(png.at<uint16_t>(0, 4), 0);  // beyond what 16 bits hold: no depth
  const cv::Mat back = png16_to_depth(png);
  EXPECT_NEAR(back.at<float>(0, 2), 12.3456f, 0.5f / 256);
}

TEST(SynthSequence, SameSeedSameBytesOtherSeedOtherTown) {
  const std::string a = test::temp_dir("synth_det_a"), b = test::temp_dir("synth_det_b"),
                    c = test::temp_dir("synth_det_c");
  SynthOptions o = small(4, 9);
  o.noise = 2;
  o.exposure = 0.2;
  o.vignetting = 0.2;
  o.moving_objects = 3;
  o.threads = 2;
  generate_sequence(o, a, "00");
  o.threads = 1;
  generate_sequence(o, b, "00");
  o.seed = 10;
  generate_sequence(o, c, "00");
  for (const char* f : {"sequences/00/image_2/000003.png", "sequences/00/image_3/000002.png",
                        "sequences/00/depth_2/000001.png", "poses/00.txt", "sequences/00/calib.txt"})
    EXPECT_EQ(slurp(a + "/" + f), slurp(b + "/" + f)) << f;
  EXPECT_NE(slurp(a + "/sequences/00/image_2/000003.png"), slurp(c + "/sequences/00/image_2/000003.png"));
  EXPECT_NE(slurp(a + "/poses/00.txt"), slurp(c + "/poses/00.txt"));
}

TEST(SynthSequence, LoopPairsOfACircleAreTheClosedFormAnswer) {
  // A circle of radius 10 m, one lap per 100 frames, driven twice: frames i, j are at the same place when
  // j - i = 0 mod 100, and frames k apart are a chord 2 r sin(pi k / 100) apart, within 3 m for k <= 4.
  std::vector<Pose> poses;
  for (int f = 0; f < 200; ++f) {
    const double a = 2 * M_PI * f / 100;
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(10 * std::cos(a), 0, 10 * std::sin(a));
    poses.push_back(T);
  }
  LoopCriteria c;
  c.min_gap = 50;
  c.max_distance = 3;
  c.max_angle_deg = 30;
  const std::vector<LoopPair> pairs = find_loop_pairs(poses, c);
  int k_max = 0;
  while (2 * 10 * std::sin(M_PI * (k_max + 1) / 100) <= 3) ++k_max;  // 4 (chord 2.51 m; 5 gives 3.13 m)
  ASSERT_EQ(k_max, 4);
  auto laps_apart = [&](int i, int j) { return std::min((j - i) % 100, 100 - (j - i) % 100) <= k_max; };
  size_t expected = 0;
  for (int j = 0; j < 200; ++j)
    for (int i = 0; i + 50 <= j; ++i) expected += laps_apart(i, j);
  EXPECT_EQ(pairs.size(), expected);
  for (const LoopPair& p : pairs)
    EXPECT_TRUE(laps_apart(static_cast<int>(p.i), static_cast<int>(p.j))) << p.i << " " << p.j;
  // Opposite-direction: none on a circle driven one way.
  EXPECT_TRUE(find_loop_pairs(poses, c, true).empty());
  // Round trip through the file format.
  const std::string dir = test::temp_dir("synth_loops");
  write_loop_pairs(dir + "/x.txt", pairs);
  EXPECT_EQ(read_loop_pairs(dir + "/x.txt"), pairs);
}

// Speeds, height and attitude of a route, and its revisits.
void check_route(const SynthScene& scene, double min_speed, double max_speed) {
  const std::vector<Pose>& T = scene.T_map_left();
  for (size_t f = 0; f < T.size(); ++f) {
    EXPECT_NEAR(-T[f].translation().y(), 1.65, 0.05) << f;  // height above the ground plane y = 0
    // Camera y axis (down) stays within ~2 deg of the map's down: small pitch and roll.
    EXPECT_GT(T[f].linear().col(1).y(), std::cos(2.0 * M_PI / 180)) << f;
    if (f == 0) continue;
    const double v = (T[f].translation() - T[f - 1].translation()).norm() * 10;
    EXPECT_GE(v, min_speed * 0.95) << f;
    EXPECT_LE(v, max_speed * 1.02) << f;
  }
}

TEST(SynthSequence, LoopRouteRevisitsInBothDirectionsOpenRouteNever) {
  SynthOptions o = small(1500, 3);
  const SynthScene loop(o);
  check_route(loop, o.min_speed, o.max_speed);
  const std::vector<Pose> P = loop.kitti_poses();
  EXPECT_GT(find_loop_pairs(P).size(), 20u);
  EXPECT_GT(find_loop_pairs(P, {}, true).size(), 20u);
  o.route = RouteKind::open;
  const SynthScene open(o);
  check_route(open, o.min_speed, o.max_speed);
  LoopCriteria wide;
  wide.max_distance = 10;  // 50 frames at >= 3 m/s round a corner stay > 10 m apart
  wide.max_angle_deg = 180;
  EXPECT_TRUE(find_loop_pairs(open.kitti_poses(), wide).empty()) << "an open route never comes back near its past";
  EXPECT_FALSE(find_loop_pairs(P, wide).empty());
  EXPECT_GT(se3::path_length_m(open.T_map_left()), 1500 * 0.1 * 5.0);
}

}  // namespace
}  // namespace nb::synth
