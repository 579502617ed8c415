#include "nb/geometry/window_edges.h"

namespace nb {

std::vector<std::pair<int, int>> pose_edges(int n) {
  std::vector<std::pair<int, int>> edges;
  for (int from = 0; from < n; ++from)
    for (int to = 0; to < n; ++to)
      if (from != to) edges.emplace_back(from, to);
  return edges;
}

std::vector<std::vector<int>> crossed_windows(int a, int b, int N) {
  std::vector<std::vector<int>> windows;
  for (const auto& [first, other] : {std::pair{a, b}, std::pair{b, a}}) {
    if (other - (N - 1) < 0) continue;
    std::vector<int> w{first};
    for (int k = 1; k < N; ++k) w.push_back(other - k);
    windows.push_back(w);
  }
  return windows;
}

std::vector<Pose> chain_window_odometry(const std::vector<WindowEdge>& edges, int window) {
  std::vector<Pose> traj{Pose::Identity()};
  const size_t per_window = static_cast<size_t>(window) * (window - 1);
  // Edge (1, 0) is index N - 1 in pose_edges order: T_t_{t+1}, points of t+1 into t.
  for (size_t w = 0; w * per_window < edges.size(); ++w)
    traj.push_back(traj.back() * edges[w * per_window + window - 1].T_to_from);
  return traj;
}

}  // namespace nb
