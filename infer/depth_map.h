// Metric depth maps from the depth net for one image: the net runs at its training size and the finest
// depth is resized back to the image (values in metres, CV_32F).
#pragma once
#include <c10/core/Device.h>

#include <opencv2/core.hpp>

#include "nb/models/depth_net.h"

namespace nb {

// bgr: 8-bit colour image of any size; (width, height): the net's input size (multiples of 32).
cv::Mat predict_depth_map(DepthNet& net, const cv::Mat& bgr, int width, int height, const c10::Device& device);

}  // namespace nb
