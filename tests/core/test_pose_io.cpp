// Trajectory files: KITTI, indexed KITTI and TUM round trips; malformed input names file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "nb/base/error.h"
#include "nb/geometry/se3.h"
#include "nb/io/pose_io.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace {

std::vector<nb::Pose> sample_poses() {
  std::vector<nb::Pose> poses;
  for (int i = 0; i < 5; ++i) {
    nb::Vec6 xi;
    xi << i, 0.5 * i, -0.2 * i, 0.1 * i, -0.3 * i, 0.05 * i;
    poses.push_back(nb::se3::exp(xi));
  }
  return poses;
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(PoseIo, RoundTripAllFormats) {
  const std::string dir = nb::test::temp_dir("pose_io");
  nb::Trajectory t;
  t.poses = sample_poses();
  t.frames = {0, 2, 3, 7, 9};
  t.stamps = {0.0, 0.1, 0.25, 0.5, 1.0};
  for (auto f : {nb::PoseFormat::kitti, nb::PoseFormat::kitti_indexed, nb::PoseFormat::tum}) {
    const std::string path = dir + "/t.txt";
    nb::write_trajectory(path, t, f);
    const nb::Trajectory r = nb::read_trajectory(path);  // format detected
    ASSERT_EQ(r.size(), t.size());
    for (size_t i = 0; i < t.size(); ++i) EXPECT_LT((r.poses[i].matrix() - t.poses[i].matrix()).norm(), 1e-8);
    const std::vector<long> expected_frames =
        f == nb::PoseFormat::kitti_indexed ? t.frames : std::vector<long>{0, 1, 2, 3, 4};
    EXPECT_EQ(r.frames, expected_frames);
    if (f == nb::PoseFormat::tum) {
      ASSERT_EQ(r.stamps.size(), t.stamps.size());
      for (size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(r.stamps[i], t.stamps[i], 1e-9);
    }
  }
}

TEST(PoseIo, ReadsRealKittiGroundTruth) {
  NB_REQUIRE_SHARED_DATA();
  const auto poses = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  ASSERT_EQ(poses.size(), 4541u);
  EXPECT_LT((poses.front().matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-6);
  // Frame 1 of 00 moved ~0.86 m forward (z), as in the file.
  EXPECT_NEAR(poses[1].translation().z(), 0.8586941, 1e-7);
}

TEST(PoseIo, MalformedLinesNameFileAndLine) {
  const std::string dir = nb::test::temp_dir("pose_io_bad");
  const std::string good = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  write_text(dir + "/short.txt", good + "1 0 0 0 0 1 0 0 0 0 1\n");
  EXPECT_NE(nb::test::error_message([&] {
              nb::read_trajectory(dir + "/short.txt");
            }).find("short.txt:2: expected 12 numbers"),
            std::string::npos);
  write_text(dir + "/nan.txt", good + good + "1 0 0 x 0 1 0 0 0 0 1 0\n");
  EXPECT_NE(
      nb::test::error_message([&] { nb::read_trajectory(dir + "/nan.txt"); }).find("nan.txt:3: not a number: 'x'"),
      std::string::npos);
  write_text(dir + "/cols.txt", "1 2 3\n");
  EXPECT_NE(nb::test::error_message([&] {
              nb::read_trajectory(dir + "/cols.txt");
            }).find("cols.txt:1: cannot tell the pose format"),
            std::string::npos);
  write_text(dir + "/order.txt", "5 " + good + "3 " + good);
  EXPECT_NE(nb::test::error_message([&] {
              nb::read_trajectory(dir + "/order.txt");
            }).find("order.txt:2: frame indices must increase"),
            std::string::npos);
  write_text(dir + "/q.txt", "0.0 1 2 3 0 0 0 0\n");
  EXPECT_NE(nb::test::error_message([&] {
              nb::read_trajectory(dir + "/q.txt");
            }).find("q.txt:1: frame 0: quaternion has zero norm"),
            std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::read_trajectory(dir + "/missing.txt"); }).find("cannot open"),
            std::string::npos);
}

TEST(PoseIo, WritesAtomicallyWithoutLeftovers) {
  const std::string dir = nb::test::temp_dir("pose_io_atomic");
  nb::write_kitti_poses(dir + "/sub/p.txt", sample_poses());
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/sub")) {
    ++files;
    EXPECT_EQ(e.path().filename(), "p.txt");
  }
  EXPECT_EQ(files, 1);
}

}  // namespace
