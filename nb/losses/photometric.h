// Photometric error between a target image and its reconstruction: (1 - a) L1 + a (1 - SSIM) / 2.
#pragma once
#include <torch/types.h>

namespace nb {

// pred, target: [B, 3, H, W] -> per-pixel error [B, 1, H, W] (channel mean), a = SSIM weight in [0, 1].
torch::Tensor photometric_error(const torch::Tensor& pred, const torch::Tensor& target, double ssim_weight);
// Mean of `error` over pixels where `mask` is 1 ([B, 1, H, W] both); 0 if the mask is empty.
torch::Tensor masked_mean(const torch::Tensor& error, const torch::Tensor& mask);

}  // namespace nb
