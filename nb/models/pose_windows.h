// The pose net over a sequence: windows of N frames through a pose function (the training module or an
// exported TorchScript one), giving the windowed pose graph's edges as poses. Shared by validation
// (chained odometry) and the inference front-end (consecutive and crossed loop windows).
#pragma once
#include <c10/core/Device.h>
#include <torch/types.h>

#include <functional>
#include <vector>

#include "nb/geometry/window_edges.h"

namespace nb {

// frames [B, 3N, H, W] in [0, 1] -> [B, N(N-1), 6] in pose_edges(N) order (nb/models/pose_net.h).
using PoseFunction = std::function<torch::Tensor(const torch::Tensor&)>;
// image [B, 3, H, W] RGB in [0, 1] -> depth in metres [B, 1, H, W] (the depth net's, or an exported one).
using DepthFunction = std::function<torch::Tensor(const torch::Tensor&)>;

constexpr int kPoseBatch = 16;  // windows per pose-net batch in predict_window_edges

// windows: the frame indices of each window (N each, the net's view order); images: per frame index
// [3, H, W] in [0, 1]. Returns N(N-1) edges per window, windows in order and edges in pose_edges() order
// within each, `window` = the window's first frame. Runs without gradients, `batch` windows at a time.
std::vector<WindowEdge> predict_window_edges(const PoseFunction& net, const std::vector<std::vector<int>>& windows,
                                             const std::vector<torch::Tensor>& images, const c10::Device& device,
                                             int batch = kPoseBatch);

// Windows of N consecutive frames of n frames, {t, t+1, ..., t+N-1}, starting every `stride` frames, the
// last one ending at frame n-1. stride 1: every window; stride N-1: each consecutive pair of frames in one
// window at 1/(N-1) of the pose net's work (key-frame tracking needs only those steps).
std::vector<std::vector<int>> consecutive_windows(int n, int N, int stride = 1);

// [4, 4] tensor (any dtype/device) -> Pose.
Pose tensor_to_pose(const torch::Tensor& T);

}  // namespace nb
