// One training batch of windows as the losses see it: consecutive left images, the first frame's right
// image, intrinsics and the stereo extrinsics. Below both the loader and the losses.
#pragma once
#include <torch/types.h>

namespace nb {

struct WindowBatch {
  torch::Tensor frames;        // [B, N, 3, H, W] consecutive left images in [0, 1]
  torch::Tensor right;         // [B, 3, H, W] the right image of frame 0
  torch::Tensor K, K_inv;      // [B, 3, 3] at (H, W)
  torch::Tensor T_right_left;  // [B, 4, 4] points of the left camera into the right camera
};

}  // namespace nb
