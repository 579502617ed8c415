// Depth net: ResNet encoder + decoder of nearest-neighbour upsampling and 3x3 convs with skips from the
// matching encoder stage, sigmoid disparity at up to 4 scales, mapped to depth in [min_depth, max_depth].
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>

#include <vector>

#include "nb/models/resnet_encoder.h"

namespace nb {

struct DepthNetOptions {
  int encoder_depth = 50;  // 18, 34, 50
  int scales = 4;          // disparity outputs at 1, 1/2, 1/4, 1/8 of the input (1..4)
  double min_depth = 0.1, max_depth = 100.0;
  // Depth the untrained net predicts (the disparity convs' bias). Starting at the sigmoid's midpoint
  // (~2 min_depth) makes every early gradient say "farther", which can saturate the sigmoid at max_depth
  // for good; a mid-range start does not.
  double initial_depth = 10.0;
};

class DepthNetImpl : public torch::nn::Module {
 public:
  explicit DepthNetImpl(const DepthNetOptions& options = {});
  // image [B, 3, H, W] in [0, 1] (H, W multiples of 32) -> sigmoid disparities, finest first:
  // disp[s] is [B, 1, H / 2^s, W / 2^s].
  std::vector<torch::Tensor> forward(const torch::Tensor& image);
  // The encoder's five feature maps (nb/models/resnet_encoder.h), which the place descriptor pools.
  std::vector<torch::Tensor> encode(const torch::Tensor& image);
  const DepthNetOptions& options() const { return options_; }

 private:
  DepthNetOptions options_;
  ResNetEncoder encoder{nullptr};
  torch::nn::ModuleList upconv0, upconv1, dispconv;  // per decoder level 4..0
};
TORCH_MODULE(DepthNet);

// Sigmoid disparity s -> depth = 1 / (1/max_depth + (1/min_depth - 1/max_depth) s).
torch::Tensor disp_to_depth(const torch::Tensor& disp, double min_depth, double max_depth);
// Its inverse on depths clamped to [min_depth, max_depth].
torch::Tensor depth_to_disp(const torch::Tensor& depth, double min_depth, double max_depth);

}  // namespace nb
