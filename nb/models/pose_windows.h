// The pose net over a sequence: every window of N consecutive frames (stride 1) through the net, giving
// the windowed pose graph's edges as poses. Shared by validation (chained odometry) and the front-end.
#pragma once
#include <c10/core/Device.h>
#include <torch/types.h>

#include <vector>

#include "nb/geometry/se3.h"
#include "nb/models/pose_net.h"

namespace nb {

struct WindowEdge {
  int window = 0;   // first frame of the window
  int i = 0, j = 0; // frame indices (not window positions)
  Pose T_j_i;       // the net's T_ij: points of frame i into frame j
};

// frames: per frame [3, H, W] in [0, 1]. Returns N(N-1) edges per window, windows in order and edges
// in pose_edges() order within each. Runs without gradients in eval mode (restoring the mode).
std::vector<WindowEdge> predict_window_edges(PoseNet& net, const std::vector<torch::Tensor>& frames,
                                             const c10::Device& device, int batch = 16);

// Odometry T_world_cam (frame 0 = identity) chained from each window's first edge T_{t+1}_t.
// Covers frames 0 .. windows + 1 - 1 (the last N - 2 frames have no window starting at them).
std::vector<Pose> chain_window_odometry(const std::vector<WindowEdge>& edges, int window);

// [4, 4] tensor (any dtype/device) -> Pose.
Pose tensor_to_pose(const torch::Tensor& T);

}  // namespace nb
