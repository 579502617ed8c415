// Test-time pose refinement: each window's edges, started at the pose net's output, moved to a minimum of
// the training's temporal photometric term under the depth net's depth (the poses alone are optimised).
// The objective gives each frame's speed where the net compresses it toward the training mean (README).
#pragma once
#include <torch/types.h>

#include <vector>

#include "nb/losses/window_loss.h"
#include "nb/models/pose_windows.h"

namespace nb {

struct PoseRefinementOptions {
  // The temporal term's levels (images 2^level times smaller), refined at in this order; empty: off.
  std::vector<int> levels;
  int iterations = 20;             // Adam steps per level
  double translation_step = 0.03;  // Adam's step at the start of each level, metres (decays linearly to 1/10)
  double rotation_step = 1e-3;     // the same for the Euler angles, radians
  bool enabled() const { return !levels.empty() && iterations > 0; }
};

// frames [B, N, 3, H, W] in [0, 1], K [B, 3, 3] at (H, W), depth [B, N, 1, H, W] metres, poses [B, N(N-1), 6]
// (pose_edges order) -> refined poses [B, N(N-1), 6], no gradient. `loss` gives the photometric term's form
// (ssim_weight, min_reprojection, automask). Windows are refined independently (Adam is per coordinate).
torch::Tensor refine_window_poses(const torch::Tensor& frames, const torch::Tensor& K, const torch::Tensor& depth,
                                  const torch::Tensor& poses, const WindowLossOptions& loss,
                                  const PoseRefinementOptions& options);

// The pose function `net` followed by the refinement with `depth` and K [3, 3] at the net's input size:
// a PoseFunction again ([B, 3N, H, W] -> [B, N(N-1), 6]). `net` itself when the options are off.
PoseFunction refined_pose_function(PoseFunction net, DepthFunction depth, torch::Tensor K,
                                   const WindowLossOptions& loss, const PoseRefinementOptions& options);

}  // namespace nb
