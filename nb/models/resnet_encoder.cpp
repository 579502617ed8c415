#include "nb/models/resnet_encoder.h"

#include <torch/nn/functional/activation.h>
#include <torch/nn/modules/activation.h>

#include "nb/base/error.h"

namespace nb {
namespace {
namespace nn = torch::nn;

nn::Conv2d conv(int64_t in, int64_t out, int64_t k, int64_t stride) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(k / 2).bias(false));
}

// One residual block: two 3x3 convs (basic) or 1x1-3x3-1x1 (bottleneck, expansion 4), projection shortcut
// when the shape changes.
class ResBlockImpl : public nn::Module {
 public:
  ResBlockImpl(int64_t in, int64_t width, int64_t stride, bool bottleneck) {
    const int64_t out = bottleneck ? 4 * width : width;
    if (bottleneck) {
      body = register_module("body", nn::Sequential(conv(in, width, 1, 1), nn::BatchNorm2d(width), nn::ReLU(true),
                                                    conv(width, width, 3, stride), nn::BatchNorm2d(width),
                                                    nn::ReLU(true), conv(width, out, 1, 1), nn::BatchNorm2d(out)));
    } else {
      body = register_module("body", nn::Sequential(conv(in, width, 3, stride), nn::BatchNorm2d(width), nn::ReLU(true),
                                                    conv(width, out, 3, 1), nn::BatchNorm2d(out)));
    }
    if (stride != 1 || in != out)
      shortcut = register_module("shortcut", nn::Sequential(conv(in, out, 1, stride), nn::BatchNorm2d(out)));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return torch::relu(body->forward(x) + (shortcut ? shortcut->forward(x) : x));
  }

 private:
  nn::Sequential body{nullptr}, shortcut{nullptr};
};
TORCH_MODULE(ResBlock);
}  // namespace

ResNetEncoderImpl::ResNetEncoderImpl(int depth, int64_t in_channels) {
  std::vector<int> blocks;
  const bool bottleneck = depth == 50;
  if (depth == 18)
    blocks = {2, 2, 2, 2};
  else if (depth == 34 || depth == 50)
    blocks = {3, 4, 6, 3};
  else
    fail("ResNet encoder depth must be 18, 34 or 50, got ", depth);
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(in_channels, 64, 7).stride(2).padding(3).bias(false)));
  bn1 = register_module("bn1", nn::BatchNorm2d(64));
  pool = register_module("pool", nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1)));
  channels_ = {64};
  int64_t in = 64;
  const int64_t widths[4] = {64, 128, 256, 512};
  for (int s = 0; s < 4; ++s) {
    nn::Sequential stage;
    for (int b = 0; b < blocks[s]; ++b) {
      stage->push_back(ResBlock(in, widths[s], b == 0 && s > 0 ? 2 : 1, bottleneck));
      in = bottleneck ? 4 * widths[s] : widths[s];
    }
    stages_.push_back(register_module("layer" + std::to_string(s + 1), stage));
    channels_.push_back(in);
  }
}

std::vector<torch::Tensor> ResNetEncoderImpl::forward(const torch::Tensor& x) {
  std::vector<torch::Tensor> features;
  features.push_back(torch::relu(bn1->forward(conv1->forward((x - 0.45) / 0.225))));
  torch::Tensor f = pool->forward(features.back());
  for (auto& stage : stages_) {
    f = stage->forward(f);
    features.push_back(f);
  }
  return features;
}

}  // namespace nb
