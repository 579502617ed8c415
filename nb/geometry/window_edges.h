// The windowed pose graph's edges as the pose net predicts them: every ordered pair of frames of a window
// of N consecutive frames, in one fixed order, and the odometry chained from them. Torch-free.
#pragma once
#include <utility>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb {

// The ordered pairs (from, to) of a window of n frames, in the pose net's output order: from = 0..n-1,
// then to = 0..n-1 skipping to == from (for n = 3: 01, 02, 10, 12, 20, 21).
std::vector<std::pair<int, int>> pose_edges(int n);
// The index of edge (from, to) in pose_edges(n) order: from (n - 1) + to, less one where to > from.
inline int pose_edge_index(int from, int to, int n) { return from * (n - 1) + (to < from ? to : to - 1); }

struct WindowEdge {
  int window = 0;        // first frame of the window
  int from = 0, to = 0;  // frame indices (not window positions)
  Pose T_to_from;        // points of frame `from` into frame `to`
};

// The paper's two crossed windows of a loop between frames a and b (frame indices in the net's view order):
// <a, b-1, ..., b-N+1> and <b, a-1, ..., a-N+1>; a window that would need a frame before 0 is left out.
std::vector<std::vector<int>> crossed_windows(int a, int b, int N);

// Whether an edge of a crossed window joins the two places: exactly one end is the window's first frame.
inline bool joins_crossed_places(const WindowEdge& e) { return (e.from == e.window) != (e.to == e.window); }

// Odometry T_world_cam (frame 0 = identity) of every frame the consecutive windows cover: chained from
// each window's edge (1, 0), T_t_{t+1}; the last N - 2 frames, where no window starts, from the last
// window's edges (p, 0), T_t0_{t0+p}. Fails unless the edges form whole windows of `window` frames.
std::vector<Pose> chain_window_odometry(const std::vector<WindowEdge>& edges, int window);

}  // namespace nb
