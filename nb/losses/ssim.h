// Structural similarity on 3x3 windows with reflection padding (C1 = 0.01^2, C2 = 0.03^2), per pixel.
#pragma once
#include <torch/types.h>

namespace nb {

// x, y: [B, C, H, W] in [0, 1] -> SSIM index per pixel and channel, [B, C, H, W] (1 = identical).
torch::Tensor ssim(const torch::Tensor& x, const torch::Tensor& y);

}  // namespace nb
