// Ground-truth depth maps in KITTI's 16-bit PNG convention: value = round(z x 256), 0 = no depth.
#pragma once
#include <string>

#include <opencv2/core.hpp>

namespace nb {

// CV_32F metres (0 = none) to CV_16U; depths beyond 65535 / 256 = 255.996 m become 0.
cv::Mat depth_to_png16(const cv::Mat& depth);
// CV_16U to CV_32F metres (0 stays 0).
cv::Mat png16_to_depth(const cv::Mat& png16);
// Reads a depth PNG (must be 16-bit single channel); nb::Error naming the file otherwise.
cv::Mat read_depth_png(const std::string& path);

}  // namespace nb
