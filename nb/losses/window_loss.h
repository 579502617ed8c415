// The training objective on one batch of windows: temporal photometric loss over every edge of the
// window graph, spatial stereo loss (metric scale), pose cycle consistency and edge-aware disparity
// smoothness, each disparity scale upsampled to the input size (multi-scale).
#pragma once
#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "nb/torch/window_batch.h"

namespace nb {

struct WindowLossOptions {
  double ssim_weight = 0.25;                                            // a in (1 - a) L1 + a (1 - SSIM) / 2
  double temporal = 1.0, stereo = 1.0, cycle = 0.1, smoothness = 1e-3;  // term weights (0 disables)
  double min_depth = 0.1, max_depth = 100.0;                            // the depth net's range (disp_to_depth)
  bool cycle_scale_free = false;  // the cycle's translations relative to its motions' lengths (CycleForm::scale_free)
  bool min_reprojection = false;  // per-pixel minimum over the sources of each target instead of the sum
  bool automask = false;          // per pixel the smaller of the warped and the unwarped source's error (static scenes)
  bool full_resolution = true;    // photometric terms at the input size (Monodepth2); false: at each disparity's size
  // The temporal term on images downsampled 2^temporal_level times (box filter, intrinsics scaled, depth
  // resized). A turn shifts every pixel alike, far beyond the basin of the input-size error, whose pull
  // back to zero rotation on the straights then outweighs it; at 1/8 the turn wins (a coarse-to-fine
  // schedule starts there).
  int temporal_level = 0;
};

struct WindowLoss {
  torch::Tensor total;                  // scalar, differentiable
  std::map<std::string, double> terms;  // weighted-before values of temporal, stereo, cycle, smoothness
};

// The batch seen at 1/factor of its size: images box-filtered (the right image where there is one),
// intrinsics scaled as PinholeCamera::resized.
WindowBatch downsampled_batch(const WindowBatch& batch, int64_t factor);

// Auto-masking's per-edge error of the unwarped source at one level (no gradient); empty without
// auto-masking. It depends on the images only, so it is computed once per image size.
std::vector<torch::Tensor> unwarped_errors(const WindowBatch& level, const WindowLossOptions& options);

// The temporal photometric term at one level: for every edge (i, j), view i rebuilt from view j with D_i
// (depth: [B, N, 1, h, w] at the level's size) and T_ij (T: [B, E, 4, 4]); the sum over edges of each
// edge's mean error over its valid pixels (or the per-target forms of min_reprojection / automask).
torch::Tensor temporal_photometric_term(const WindowBatch& level, const torch::Tensor& depth, const torch::Tensor& T,
                                        const std::vector<torch::Tensor>& unwarped, const WindowLossOptions& options);

// disps: per scale, [B * N, 1, h, w] sigmoid disparities of the frames (frame-major within each window:
// index b * N + i). poses: [B, N(N-1), 6] from the pose net.
WindowLoss window_loss(const WindowBatch& batch, const std::vector<torch::Tensor>& disps, const torch::Tensor& poses,
                       const WindowLossOptions& options);

}  // namespace nb
