// Metric depth maps from a depth function (the exported depth net) for one image: the net runs at its
// input size and the depth is resized back to the image (values in metres, CV_32F).
#pragma once
#include <c10/core/Device.h>
#include <torch/types.h>

#include <opencv2/core.hpp>

#include "nb/models/pose_windows.h"

namespace nb {

// bgr: 8-bit colour image of any size; (width, height): the net's input size.
cv::Mat predict_depth_map(const DepthFunction& net, const cv::Mat& bgr, int width, int height,
                          const c10::Device& device);

}  // namespace nb
