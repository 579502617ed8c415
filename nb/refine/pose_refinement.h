// Test-time pose refinement: the pose net's window edges, started at its output, moved to a minimum of a
// photometric error under the depth net's depth (the nets fixed). The objective gives each frame's speed
// where the net compresses it toward the training mean (README). Direct alignment by default, Adam as the
// reference (PoseRefinementOptions::method).
#pragma once
#include <c10/core/Device.h>
#include <torch/types.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "nb/geometry/window_edges.h"
#include "nb/losses/window_loss.h"
#include "nb/models/pose_windows.h"
#include "nb/refine/pose_refinement_options.h"

namespace nb {

// The pose function `net` followed by the refinement with `depth` and K [3, 3] at the net's input size,
// window by window (the depth of each window's frames): a PoseFunction again ([B, 3N, H, W] -> [B, N(N-1), 6]).
// `loss` is the photometric form Adam minimises. `net` itself when the options are off.
PoseFunction refined_pose_function(PoseFunction net, DepthFunction depth, torch::Tensor K,
                                   const WindowLossOptions& loss, const PoseRefinementOptions& options);

// The direct path of refined_pose_function on one batch of windows: frames [B, N, 3, H, W] in [0, 1], depth
// [B, N, 1, H, W] at the same size, the start poses [B, N(N-1), 6] (pose_edges order), K [3, 3] or per
// window [B, 3, 3] -> the refined poses, same shape, no gradient (the distillation target in training).
torch::Tensor direct_refined_poses(const torch::Tensor& frames, const torch::Tensor& depth, const torch::Tensor& poses,
                                   const torch::Tensor& K, const DirectAlignmentOptions& options);

struct RefinementTiming {
  double depth_s = 0, align_s = 0;  // the depth net; image pyramids and alignment
  size_t depth_frames = 0, pairs = 0;
};

// Edges of any windows of a sequence (predict_window_edges' output) refined by direct alignment, each distinct
// (from, to) pair aligned once (consecutive windows of N = 3 hold 4 pairs per frame), started at its first
// edge's pose: edge (from, to) aligns `to` to `from`'s pixels under `from`'s depth. Pairs go in chunks of 64
// in order of first appearance; a frame is held from its first chunk to its last, so each frame's depth is
// computed once. images: per frame [3, H, W] in [0, 1]; K at (W, H).
std::vector<WindowEdge> refine_window_edges(const std::vector<WindowEdge>& edges,
                                            const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                                            const Eigen::Matrix3d& K, const DirectAlignmentOptions& options,
                                            const c10::Device& device, RefinementTiming* timing = nullptr);

// The depth net on images[frames[k]], kDepthBatch at a time: one depth pyramid of `levels` levels per frame, in order.
constexpr int kDepthBatch = 16;  // frames per depth-net batch in depth_pyramids
std::vector<std::vector<cv::Mat>> depth_pyramids(const std::vector<int>& frames,
                                                 const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                                                 const c10::Device& device, int levels);
// The number of pyramid levels the options' levels need.
int pyramid_levels(const DirectAlignmentOptions& options);

// [3, H, W] RGB in [0, 1] -> CV_32F luma (BT.601) in [0, 1].
cv::Mat grey_image(const torch::Tensor& rgb);
// [1, H, W] or [H, W] -> CV_32F (a copy).
cv::Mat depth_image(const torch::Tensor& depth);

}  // namespace nb
