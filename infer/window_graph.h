// The front-end's windowed pose graph (the paper's): every frame a node, every ordered pair of a window
// of N consecutive frames a local edge measured by the pose net; nodes start at the chained odometry.
#pragma once
#include <vector>

#include "backend/pose_graph/pose_graph.h"
#include "nb/models/pose_windows.h"

namespace nb {

struct EdgeNoise {
  double trans_sigma_m = 0.05, rot_sigma_rad = 0.005;
  Mat6 information() const;  // diag(1/sigma_t^2 x3, 1/sigma_r^2 x3), [t; w] order
};

// Nodes 0..n-1 for n = windows + N - 1 frames: chained T_{t}_{t+1} of each window, the last window's
// edges (p, 0) for its frames past the chain. Edge (a, b) measures T_a_b, the inverse direction of the
// net's T_ab, so e = log(T_a_b^-1 T_w_a^-1 T_w_b) as in nb::posegraph.
posegraph::PoseGraph build_window_graph(const std::vector<WindowEdge>& edges, int window, const EdgeNoise& noise);

}  // namespace nb
