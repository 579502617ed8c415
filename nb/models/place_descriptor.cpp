#include "nb/models/place_descriptor.h"

#include <torch/nn/functional/normalization.h>

#include "nb/base/error.h"

namespace nb {
namespace {
namespace F = torch::nn::functional;

torch::Tensor unit_rows(const torch::Tensor& x) { return F::normalize(x, F::NormalizeFuncOptions().p(2).dim(1)); }

// GeM over the spatial dimensions: (mean x^p)^(1/p) per channel; the features are ReLU outputs (>= 0).
torch::Tensor gem(const torch::Tensor& features) {
  return features.clamp_min(1e-6).pow(kPlaceGemPower).mean({2, 3}).pow(1.0 / kPlaceGemPower);
}
}  // namespace

torch::Tensor place_descriptor(const std::vector<torch::Tensor>& features) {
  if (features.size() < 2) fail("place descriptor: needs the encoder's last two feature maps, got ", features.size());
  std::vector<torch::Tensor> parts;
  for (size_t stage = features.size() - 2; stage < features.size(); ++stage)
    for (const torch::Tensor& region : features[stage].chunk(kPlaceRegions, 3)) parts.push_back(unit_rows(gem(region)));
  return unit_rows(torch::cat(parts, 1));
}

}  // namespace nb
