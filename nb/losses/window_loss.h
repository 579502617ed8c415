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
  double ssim_weight = 0.25;                 // a in (1 - a) L1 + a (1 - SSIM) / 2
  double temporal = 1.0, stereo = 1.0, cycle = 0.1, smoothness = 1e-3;  // term weights (0 disables)
  double min_depth = 0.1, max_depth = 100.0;  // the depth net's range (disp_to_depth)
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
  torch::Tensor total;                   // scalar, differentiable
  std::map<std::string, double> terms;   // weighted-before values of temporal, stereo, cycle, smoothness
};

// disps: per scale, [B * N, 1, h, w] sigmoid disparities of the frames (frame-major within each window:
// index b * N + i). poses: [B, N(N-1), 6] from the pose net.
WindowLoss window_loss(const WindowBatch& batch, const std::vector<torch::Tensor>& disps, const torch::Tensor& poses,
                       const WindowLossOptions& options);

}  // namespace nb
