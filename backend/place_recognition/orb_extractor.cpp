#include "backend/place_recognition/orb_extractor.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"

namespace nb::place {

OrbConfig read_orb_config(ConfigReader r) {
  OrbConfig c;
  r.get("features", c.features, 10, 100000);
  r.get("scale_factor", c.scale_factor, 1.01, 2.0);
  r.get("levels", c.levels, 1, 16);
  r.get("fast_threshold", c.fast_threshold, 1, 255);
  r.get("min_fast_threshold", c.min_fast_threshold, 1, c.fast_threshold);
  r.get("edge_threshold", c.edge_threshold, 3, 100);
  r.get("grid_cols", c.grid_cols, 1, 100);
  r.get("grid_rows", c.grid_rows, 1, 100);
  r.get("oversample", c.oversample, 1.0, 20.0);
  r.finish();
  return c;
}

OrbExtractor::OrbExtractor(const OrbConfig& c) : config_(c) {
  const int candidates = static_cast<int>(std::lround(c.features * c.oversample));
  const auto make = [&](int n, int threshold) {
    return cv::ORB::create(n, static_cast<float>(c.scale_factor), c.levels, c.edge_threshold, 0, 2,
                           cv::ORB::HARRIS_SCORE, 31, threshold);
  };
  detector_ = make(candidates, c.fast_threshold);
  detector_low_ = make(candidates, c.min_fast_threshold);
}

OrbFeatures OrbExtractor::extract(const cv::Mat& image) const {
  if (image.empty() || image.depth() != CV_8U) fail("ORB: expected a non-empty 8-bit image");
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);

  // One pass: descriptors for every candidate (cheaper than building the pyramid again for the kept ones).
  std::vector<cv::KeyPoint> candidates;
  cv::Mat descriptors;
  detector_->detectAndCompute(grey, cv::noArray(), candidates, descriptors);
  if (static_cast<int>(candidates.size()) < config_.features)
    detector_low_->detectAndCompute(grey, cv::noArray(), candidates, descriptors);

  // Round robin over grid cells, strongest first within each cell.
  const int cols = config_.grid_cols, rows = config_.grid_rows;
  std::vector<std::vector<int>> cells(static_cast<size_t>(cols * rows));
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    const cv::Point2f& p = candidates[static_cast<size_t>(i)].pt;
    const int cx = std::clamp(static_cast<int>(p.x * cols / grey.cols), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(p.y * rows / grey.rows), 0, rows - 1);
    cells[static_cast<size_t>(cy * cols + cx)].push_back(i);
  }
  for (auto& cell : cells)
    std::sort(cell.begin(), cell.end(), [&](int a, int b) { return candidates[a].response > candidates[b].response; });
  const size_t target = std::min(candidates.size(), static_cast<size_t>(config_.features));
  OrbFeatures out;
  out.keypoints.reserve(target);
  out.descriptors.reserve(target);
  for (size_t rank = 0; out.keypoints.size() < target; ++rank)
    for (const auto& cell : cells)
      if (rank < cell.size() && out.keypoints.size() < target) {
        out.keypoints.push_back(candidates[static_cast<size_t>(cell[rank])]);
        out.descriptors.push_back(descriptor_from_row(descriptors, cell[rank]));
      }
  return out;
}

}  // namespace nb::place
