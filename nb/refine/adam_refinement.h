// The first test-time pose refinement, kept as the reference of the direct one (bench_refine): each window's
// edges moved by Adam through autograd to a minimum of the training's temporal photometric term (every
// pixel, L1 + SSIM) under the depth net's depth, the poses alone optimised.
#pragma once
#include <torch/types.h>

#include "nb/losses/window_loss.h"
#include "nb/refine/pose_refinement_options.h"

namespace nb {

// frames [B, N, 3, H, W] in [0, 1], K [B, 3, 3] at (H, W), depth [B, N, 1, H, W] metres, poses [B, N(N-1), 6]
// (pose_edges order) -> refined poses [B, N(N-1), 6], no gradient. `loss` gives the photometric term's form
// (ssim_weight, min_reprojection, automask). Windows are refined independently (Adam is per coordinate).
// Uses options.levels, iterations (Adam steps per level), translation_step and rotation_step.
torch::Tensor adam_refined_poses(const torch::Tensor& frames, const torch::Tensor& K, const torch::Tensor& depth,
                                 const torch::Tensor& poses, const WindowLossOptions& loss,
                                 const PoseRefinementOptions& options);

}  // namespace nb
