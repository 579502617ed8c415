#include "nb/data/depth_png.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "nb/base/error.h"

namespace nb {

cv::Mat depth_to_png16(const cv::Mat& depth) {
  CV_Assert(depth.type() == CV_32F);
  cv::Mat out(depth.size(), CV_16U);
  for (int r = 0; r < depth.rows; ++r) {
    const float* z = depth.ptr<float>(r);
    uint16_t* o = out.ptr<uint16_t>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const double v = std::round(z[c] * 256.0);
      o[c] = v > 0 && v < 65535.5 ? static_cast<uint16_t>(v) : 0;
    }
  }
  return out;
}

cv::Mat png16_to_depth(const cv::Mat& png16) {
  CV_Assert(png16.type() == CV_16U);
  cv::Mat out;
  png16.convertTo(out, CV_32F, 1.0 / 256);
  return out;
}

cv::Mat read_depth_png(const std::string& path) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) fail("cannot read depth image ", path);
  if (m.type() != CV_16U) fail(path, ": depth image must be 16-bit single channel");
  return png16_to_depth(m);
}

}  // namespace nb
