// ORB features spread over the image: OpenCV's ORB over-samples candidates, a grid keeps the strongest of
// each cell in turn, and a lower FAST threshold is tried when an image yields too few.
#pragma once
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "backend/place_recognition/binary_descriptor.h"
#include "nb/config/config_reader.h"

namespace nb::place {

struct OrbConfig {
  int features = 500;  // suits 416x128; 1000-2000 at KITTI's 1241x376
  double scale_factor = 1.2;
  int levels = 8;
  int fast_threshold = 20;
  int min_fast_threshold = 7;  // used when the image gives fewer than `features` candidates
  int edge_threshold = 19;     // pixels kept free at the border of each pyramid level
  int grid_cols = 8, grid_rows = 4;
  double oversample = 3;  // candidates detected per feature kept
};
// Reads the keys of OrbConfig (same names) from `reader` and checks their ranges.
OrbConfig read_orb_config(ConfigReader reader);

struct OrbFeatures {
  std::vector<cv::KeyPoint> keypoints;  // level-0 pixel coordinates
  std::vector<Descriptor> descriptors;
};

class OrbExtractor {
 public:
  explicit OrbExtractor(const OrbConfig& config);
  // Grey or BGR 8-bit image. Not thread-safe (one extractor per thread).
  OrbFeatures extract(const cv::Mat& image) const;
  const OrbConfig& config() const { return config_; }

 private:
  OrbConfig config_;
  cv::Ptr<cv::ORB> detector_, detector_low_;
};

}  // namespace nb::place
