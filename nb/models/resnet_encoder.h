// ResNet-18/34/50 image encoder (basic or bottleneck blocks with batch norm), trained from scratch.
// Returns the five feature maps the depth decoder uses as skips, at strides 2, 4, 8, 16 and 32.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/pooling.h>

#include <vector>

namespace nb {

class ResNetEncoderImpl : public torch::nn::Module {
 public:
  // depth: 18, 34 or 50 (else nb::Error); in_channels: 3 for one RGB image.
  explicit ResNetEncoderImpl(int depth = 50, int64_t in_channels = 3);
  // x: [B, C, H, W] in [0, 1] (normalised inside). Features: 64@/2, then the four stages @/4../32.
  std::vector<torch::Tensor> forward(const torch::Tensor& x);
  // Channels of the five feature maps: {64, 64, 128, 256, 512}, x4 for the last four with bottlenecks.
  const std::vector<int64_t>& channels() const { return channels_; }

 private:
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::MaxPool2d pool{nullptr};
  std::vector<torch::nn::Sequential> stages_;
  std::vector<int64_t> channels_;
};
TORCH_MODULE(ResNetEncoder);

}  // namespace nb
