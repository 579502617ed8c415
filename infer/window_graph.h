// The front-end's windowed pose graph (the paper's): every frame a node, every ordered pair of a window
// of N consecutive frames a local edge measured by the pose net; nodes start at the chained odometry.
#pragma once
#include <vector>

#include "backend/pose_graph/pose_graph.h"
#include "nb/geometry/window_edges.h"

namespace nb {

// One standard deviation for the three translations and one for the three rotations (nb_infer's
// --local-sigma-* / --loop-sigma-* flags); per-axis sigmas are nb::EdgeSigmas (nb/eval/edge_sigmas.h).
struct EdgeNoise {
  double trans_sigma_m = 0.05, rot_sigma_rad = 0.005;
  Mat6 information() const;  // information_from_sigmas of (t, t, t, r, r, r)
};

// A window edge (from, to, T_to_from) as the graph edge from `from` to `to` measuring T_from_to.
posegraph::Edge graph_edge(const WindowEdge& w, const Mat6& information, posegraph::EdgeKind kind);

// Nodes 0..n-1 for n = windows + N - 1 frames: chained T_t_{t+1} of each window, the last window's
// edges (p, 0) for its frames past the chain. Window edge (a, b) gives graph edge from a to b measuring
// T_a_b = T_to_from^-1, so e = log(T_a_b^-1 T_world_a^-1 T_world_b) as in nb::posegraph. Every edge gets
// `information` ([t; w] order).
posegraph::PoseGraph build_window_graph(const std::vector<WindowEdge>& edges, int window, const Mat6& information);

// Key-frame tracking's graph (nb/refine/keyframe_tracking.h): one edge into each frame 1..n-1 from an earlier
// frame; nodes start at the poses composed along them.
posegraph::PoseGraph build_tracking_graph(const std::vector<WindowEdge>& edges, const Mat6& information);

}  // namespace nb
