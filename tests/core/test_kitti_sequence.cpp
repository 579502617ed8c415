// KITTI odometry reader on the real calib and frames in ../shared/data/kitti.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "nb/base/error.h"
#include "nb/data/kitti_sequence.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace {
namespace fs = std::filesystem;

TEST(KittiCalib, RealCalibIntrinsicsAndBaseline) {
  NB_REQUIRE_SHARED_DATA();
  const nb::KittiCalib c = nb::read_kitti_calib(nb::test::shared_data("kitti/sequences/00/calib.txt"), 1241, 376);
  const nb::PinholeCamera cam = c.camera(2);
  EXPECT_DOUBLE_EQ(cam.fx, 718.856);
  EXPECT_DOUBLE_EQ(cam.cx, 607.1928);
  EXPECT_DOUBLE_EQ(cam.cy, 185.2157);
  // Camera 2 sits ~6 cm right of camera 0; t = K^-1 P2(:,3) includes the non-zero y/z parts.
  EXPECT_NEAR(c.offset(2).x(), (45.38225 - 607.1928 * 3.779761e-3) / 718.856, 1e-12);
  EXPECT_NEAR(c.offset(2).z(), 3.779761e-3, 1e-12);
  // The colour stereo baseline from P2/P3 (0.5327 m; KITTI quotes 0.54 m) and the grey one from P1.
  EXPECT_NEAR(c.baseline(2, 3), 0.5333, 5e-4);
  EXPECT_NEAR(c.baseline(0, 1), 386.1448 / 718.856, 1e-12);
}

TEST(PinholeCamera, ResizeScalesIntrinsics) {
  const nb::PinholeCamera cam{718.856, 718.856, 607.1928, 185.2157, 1241, 376};
  const nb::PinholeCamera r = cam.resized(416, 128);
  EXPECT_NEAR(r.fx, 718.856 * 416 / 1241, 1e-12);
  EXPECT_NEAR(r.fy, 718.856 * 128 / 376, 1e-12);
  EXPECT_NEAR(r.cx, 607.1928 * 416 / 1241, 1e-12);
  EXPECT_NEAR(r.cy, 185.2157 * 128 / 376, 1e-12);
  EXPECT_EQ(r.width, 416);
  EXPECT_EQ(r.height, 128);
}

TEST(KittiSequence, ReadsRealSequence00) {
  NB_REQUIRE_SHARED_DATA();
  const nb::KittiSequence seq(nb::test::shared_data("kitti"), "00");
  EXPECT_EQ(seq.size(), 4541u);
  EXPECT_EQ(seq.width(), 1241);
  EXPECT_EQ(seq.height(), 376);
  ASSERT_TRUE(seq.has_poses());
  EXPECT_EQ(seq.poses().size(), 4541u);
  EXPECT_EQ(seq.available_frames(2), (std::vector<size_t>{0, 1}));
  const cv::Mat colour = seq.image(2, 0);
  EXPECT_EQ(colour.type(), CV_8UC3);
  EXPECT_EQ(colour.cols, 1241);
  const cv::Mat grey = seq.image(0, 3, false, 416, 128);
  EXPECT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(grey.size(), cv::Size(416, 128));
  const cv::Mat grey_as_colour = seq.image(0, 3, true);
  EXPECT_EQ(grey_as_colour.type(), CV_8UC3);
  const nb::PinholeCamera cam = seq.camera(2, 416, 128);
  EXPECT_NEAR(cam.fx, 718.856 * 416 / 1241, 1e-9);
}

TEST(KittiSequence, Sequence06HasItsOwnFrameSizeAndNoCalib) {
  NB_REQUIRE_SHARED_DATA();
  EXPECT_THROW(nb::KittiSequence(nb::test::shared_data("kitti"), "06"), nb::Error);  // calib.txt missing
  const nb::KittiSequence seq(nb::test::shared_data("kitti"), "06", /*allow_missing_calib=*/true);
  EXPECT_EQ(seq.size(), 1101u);
  EXPECT_EQ(seq.width(), 1226);
  EXPECT_EQ(seq.height(), 370);
}

TEST(KittiSequence, MissingImageErrorNamesThePath) {
  NB_REQUIRE_SHARED_DATA();
  const nb::KittiSequence seq(nb::test::shared_data("kitti"), "00");
  const std::string message = nb::test::error_message([&] { seq.image(2, 5); });
  EXPECT_NE(message.find("image not found: "), std::string::npos) << message;
  EXPECT_NE(message.find("sequences/00/image_2/000005.png"), std::string::npos) << message;
  EXPECT_THROW(seq.image(2, 99999), nb::Error);
}

TEST(KittiSequence, UnreadableImageAndBadCalib) {
  const std::string root = nb::test::temp_dir("kitti_bad");
  const fs::path dir = fs::path(root) / "sequences" / "00";
  fs::create_directories(dir / "image_2");
  std::ofstream(dir / "times.txt") << "0.0\n0.1\n";
  std::ofstream(dir / "image_2" / "000000.png") << "not a png";
  std::ofstream(dir / "calib.txt") << "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nP1: 1 0 0\n";
  std::string message = nb::test::error_message([&] { nb::KittiSequence(root, "00"); });
  EXPECT_NE(message.find("cannot read image"), std::string::npos) << message;
  fs::remove(dir / "image_2" / "000000.png");
  message = nb::test::error_message([&] { nb::KittiSequence(root, "00"); });
  EXPECT_NE(message.find("calib.txt:2: P1: expected 12 numbers, got 3"), std::string::npos) << message;
}

}  // namespace

namespace {

TEST(KittiSequence, GroundTruthDepthInKittiConvention) {
  const std::string root = nb::test::temp_dir("kitti_depth");
  const fs::path dir = fs::path(root) / "sequences" / "00";
  fs::create_directories(dir / "image_2");
  fs::create_directories(dir / "depth_2");
  std::ofstream(dir / "times.txt") << "0.0\n0.1\n";
  std::ofstream(dir / "calib.txt") << "P0: 100 0 32 0 0 100 16 0 0 0 1 0\nP1: 100 0 32 -54 0 100 16 0 0 0 1 0\n"
                                      "P2: 100 0 32 0 0 100 16 0 0 0 1 0\nP3: 100 0 32 -54 0 100 16 0 0 0 1 0\n";
  cv::imwrite((dir / "image_2" / "000000.png").string(), cv::Mat(32, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::Mat raw(32, 64, CV_16U, cv::Scalar(0));
  raw.at<uint16_t>(5, 7) = 2560;   // 10 m
  raw.at<uint16_t>(6, 7) = 65535;  // 255.996 m
  cv::imwrite((dir / "depth_2" / "000000.png").string(), raw);
  cv::imwrite((dir / "depth_2" / "000001.png").string(), cv::Mat(32, 64, CV_8UC3, cv::Scalar(0)));
  const nb::KittiSequence seq(root, "00");
  ASSERT_TRUE(seq.has_depth(2, 0));
  const cv::Mat d = seq.depth(2, 0);
  ASSERT_EQ(d.type(), CV_32F);
  EXPECT_FLOAT_EQ(d.at<float>(5, 7), 10.0f);
  EXPECT_FLOAT_EQ(d.at<float>(6, 7), 65535.0f / 256);
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 0.0f);
  EXPECT_EQ(seq.depth(2, 0, 32, 16).size(), cv::Size(32, 16));
  EXPECT_NE(nb::test::error_message([&] { seq.depth(2, 1); }).find("must be 16-bit"), std::string::npos);
  EXPECT_FALSE(seq.has_depth(3, 0));
  EXPECT_NE(nb::test::error_message([&] { seq.depth(3, 0); }).find("depth image not found"), std::string::npos);
}

}  // namespace
