// Edge-aware smoothness of disparity: first differences of mean-normalised disparity, down-weighted
// where the image has edges (exp(-|dI|)).
#pragma once
#include <torch/types.h>

namespace nb {

// disp: [B, 1, H, W], image: [B, 3, H, W] at the same size -> scalar.
torch::Tensor edge_aware_smoothness(const torch::Tensor& disp, const torch::Tensor& image);

}  // namespace nb
