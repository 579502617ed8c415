// ORB extraction on a real KITTI frame: features spread over the grid more evenly than plain OpenCV ORB,
// and the lower FAST threshold keeps the count up on a low-contrast image.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "backend/place_recognition/orb_extractor.h"
#include "support/test_data.h"

namespace nb::place {
namespace {

// Share of features in the fullest of the 8 x 4 cells, and the number of cells with a feature.
std::pair<double, int> spread(const std::vector<cv::KeyPoint>& kps, const cv::Size& size) {
  std::vector<int> count(32, 0);
  for (const cv::KeyPoint& kp : kps)
    count[std::min(3, static_cast<int>(kp.pt.y * 4 / size.height)) * 8 +
          std::min(7, static_cast<int>(kp.pt.x * 8 / size.width))]++;
  return {static_cast<double>(*std::max_element(count.begin(), count.end())) / kps.size(),
          static_cast<int>(std::count_if(count.begin(), count.end(), [](int c) { return c > 0; }))};
}

TEST(OrbExtractor, SpreadsFeaturesOverTheImage) {
  NB_REQUIRE_SHARED_DATA();
  const cv::Mat image = cv::imread(test::shared_data("kitti/sequences/00/image_0/000002.png"), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  const OrbConfig cfg;
  const OrbFeatures f = OrbExtractor(cfg).extract(image);
  ASSERT_EQ(f.keypoints.size(), f.descriptors.size());
  EXPECT_EQ(static_cast<int>(f.keypoints.size()), cfg.features);

  std::vector<cv::KeyPoint> plain;
  cv::ORB::create(cfg.features, static_cast<float>(cfg.scale_factor), cfg.levels, cfg.edge_threshold)
      ->detect(image, plain);
  const auto [ours_max, ours_cells] = spread(f.keypoints, image.size());
  const auto [plain_max, plain_cells] = spread(plain, image.size());
  EXPECT_LT(ours_max, 0.75 * plain_max) << "fullest cell: ours " << ours_max << ", plain ORB " << plain_max;
  EXPECT_GE(ours_cells, plain_cells);
}

TEST(OrbExtractor, LowContrastFallsBackToTheLowerThreshold) {
  NB_REQUIRE_SHARED_DATA();
  cv::Mat image = cv::imread(test::shared_data("kitti/sequences/00/image_0/000002.png"), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  image.convertTo(image, CV_8U, 0.15, 100);  // flat, hazy copy
  OrbConfig cfg;
  cfg.features = 1000;
  std::vector<cv::KeyPoint> plain;
  cv::ORB::create(cfg.features * 3, 1.2f, cfg.levels, cfg.edge_threshold, 0, 2, cv::ORB::HARRIS_SCORE, 31,
                  cfg.fast_threshold)
      ->detect(image, plain);
  ASSERT_LT(static_cast<int>(plain.size()), cfg.features) << "the hazy image should be below the normal threshold";
  const OrbFeatures f = OrbExtractor(cfg).extract(image);
  EXPECT_GT(f.keypoints.size(), plain.size() + 100);
  cfg.min_fast_threshold = cfg.fast_threshold;  // no fallback: only what the normal threshold finds
  EXPECT_EQ(OrbExtractor(cfg).extract(image).keypoints.size(), plain.size());
}

}  // namespace
}  // namespace nb::place
