#include "infer/depth_map.h"

#include <torch/torch.h>

#include <opencv2/imgproc.hpp>

#include "nb/torch/window_dataset.h"

namespace nb {

cv::Mat predict_depth_map(const DepthFunction& net, const cv::Mat& bgr, int width, int height,
                          const c10::Device& device) {
  torch::NoGradGuard no_grad;
  cv::Mat resized;
  cv::resize(bgr, resized, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  const auto depth =
      net(image_to_tensor(resized).unsqueeze(0).to(device)).squeeze().to(torch::kCPU, torch::kFloat32).contiguous();
  const cv::Mat small(height, width, CV_32F, depth.data_ptr<float>());
  cv::Mat out;
  cv::resize(small, out, bgr.size(), 0, 0, cv::INTER_LINEAR);  // copies out of the tensor's memory
  return out;
}

}  // namespace nb
