#include "infer/depth_map.h"

#include <torch/torch.h>

#include <opencv2/imgproc.hpp>

#include "nb/torch/window_dataset.h"

namespace nb {

cv::Mat predict_depth_map(DepthNet& net, const cv::Mat& bgr, int width, int height, const c10::Device& device) {
  const bool was_training = net->is_training();
  net->eval();
  torch::NoGradGuard no_grad;
  cv::Mat resized;
  cv::resize(bgr, resized, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  const auto disp = net->forward(image_to_tensor(resized).unsqueeze(0).to(device)).front();
  const auto depth = disp_to_depth(disp, net->options().min_depth, net->options().max_depth)
                         .squeeze()
                         .to(torch::kCPU, torch::kFloat32)
                         .contiguous();
  net->train(was_training);
  const cv::Mat small(height, width, CV_32F, depth.data_ptr<float>());
  cv::Mat out;
  cv::resize(small, out, bgr.size(), 0, 0, cv::INTER_LINEAR);  // copies out of the tensor's memory
  return out;
}

}  // namespace nb
