#include "nb/models/place_descriptor.h"

#include <torch/nn/functional/normalization.h>
#include <torch/nn/functional/pooling.h>

#include "nb/base/error.h"

namespace nb {
namespace {
namespace F = torch::nn::functional;

torch::Tensor unit_along(const torch::Tensor& x, int64_t dim) {
  return F::normalize(x, F::NormalizeFuncOptions().p(2).dim(dim));
}

// Each strip's GeM, (mean x^p)^(1/p) per channel, at unit length over the channels: [B, C, H, W] -> [B, R, C].
// The features are ReLU outputs (>= 0); the clamp keeps pow's gradient finite.
torch::Tensor strip_descriptors(const torch::Tensor& features) {
  const auto pooled = F::adaptive_avg_pool2d(features.clamp_min(1e-6).pow(kPlaceGemPower),
                                             F::AdaptiveAvgPool2dFuncOptions({1, kPlaceRegions}));
  return unit_along(pooled.pow(1.0 / kPlaceGemPower).flatten(2), 1).transpose(1, 2);
}
}  // namespace

torch::Tensor place_descriptor(const std::vector<torch::Tensor>& features) {
  if (features.size() < 2) fail("place descriptor: needs the encoder's last two feature maps, got ", features.size());
  const size_t n = features.size();
  return unit_along(
      torch::cat({strip_descriptors(features[n - 2]).flatten(1), strip_descriptors(features[n - 1]).flatten(1)}, 1), 1);
}

}  // namespace nb
