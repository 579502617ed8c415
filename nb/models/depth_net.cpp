#include "nb/models/depth_net.h"

#include <torch/nn/functional/activation.h>
#include <torch/nn/functional/padding.h>
#include <torch/nn/functional/upsampling.h>

#include <cmath>

#include "nb/base/error.h"

namespace nb {
namespace {
namespace nn = torch::nn;
namespace F = torch::nn::functional;
constexpr int64_t kDecoderChannels[5] = {16, 32, 64, 128, 256};

// 3x3 conv on a reflection-padded input, so borders are not pulled towards zero.
torch::Tensor conv3x3(nn::Module& m, const torch::Tensor& x) {
  return m.as<nn::Conv2d>()->forward(F::pad(x, F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReflect)));
}
}  // namespace

DepthNetImpl::DepthNetImpl(const DepthNetOptions& options) : options_(options) {
  if (options.scales < 1 || options.scales > 4) fail("depth net scales must be 1..4, got ", options.scales);
  if (!(options.min_depth > 0 && options.max_depth > options.min_depth))
    fail("depth range must satisfy 0 < min_depth < max_depth, got ", options.min_depth, ", ", options.max_depth);
  encoder = register_module("encoder", ResNetEncoder(options.encoder_depth, 3));
  const auto& enc = encoder->channels();
  if (!(options.initial_depth > options.min_depth && options.initial_depth < options.max_depth))
    fail("initial depth ", options.initial_depth, " must lie inside the depth range");
  const double s0 =
      depth_to_disp(torch::full({}, options.initial_depth, torch::kFloat64), options.min_depth, options.max_depth)
          .item<double>();
  for (int i = 4; i >= 0; --i) {
    const int64_t in0 = i == 4 ? enc[4] : kDecoderChannels[i + 1];
    upconv0->push_back(nn::Conv2d(nn::Conv2dOptions(in0, kDecoderChannels[i], 3)));
    const int64_t in1 = kDecoderChannels[i] + (i > 0 ? enc[i - 1] : 0);
    upconv1->push_back(nn::Conv2d(nn::Conv2dOptions(in1, kDecoderChannels[i], 3)));
    if (i < options.scales) {
      nn::Conv2d disp(nn::Conv2dOptions(kDecoderChannels[i], 1, 3));
      torch::NoGradGuard no_grad;
      disp->bias.fill_(std::log(s0 / (1 - s0)));
      dispconv->push_back(disp);
    }
  }
  register_module("upconv0", upconv0);
  register_module("upconv1", upconv1);
  register_module("dispconv", dispconv);
}

std::vector<torch::Tensor> DepthNetImpl::encode(const torch::Tensor& image) {
  if (image.size(2) % 32 != 0 || image.size(3) % 32 != 0)
    fail("depth net input must be a multiple of 32 in width and height, got ", image.size(3), "x", image.size(2));
  return encoder->forward(image);
}

std::vector<torch::Tensor> DepthNetImpl::forward(const torch::Tensor& image) {
  const auto features = encode(image);
  std::vector<torch::Tensor> disps(options_.scales);
  torch::Tensor x = features[4];
  size_t level = 0, disp_index = 0;
  for (int i = 4; i >= 0; --i, ++level) {
    x = F::elu(conv3x3(*upconv0[level], x));
    x = F::interpolate(x,
                       F::InterpolateFuncOptions().scale_factor(std::vector<double>{2.0, 2.0}).mode(torch::kNearest));
    if (i > 0) x = torch::cat({x, features[i - 1]}, 1);
    x = F::elu(conv3x3(*upconv1[level], x));
    if (i < options_.scales) disps[i] = torch::sigmoid(conv3x3(*dispconv[disp_index++], x));
  }
  return disps;
}

torch::Tensor disp_to_depth(const torch::Tensor& disp, double min_depth, double max_depth) {
  const double lo = 1.0 / max_depth, hi = 1.0 / min_depth;
  return 1.0 / (lo + (hi - lo) * disp);
}

torch::Tensor depth_to_disp(const torch::Tensor& depth, double min_depth, double max_depth) {
  const double lo = 1.0 / max_depth, hi = 1.0 / min_depth;
  return (1.0 / depth.clamp(min_depth, max_depth) - lo) / (hi - lo);
}

}  // namespace nb
