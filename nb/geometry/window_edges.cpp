#include "nb/geometry/window_edges.h"

#include "nb/base/error.h"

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
  const size_t per_window = static_cast<size_t>(window) * (window - 1);
  if (window < 2 || edges.empty() || edges.size() % per_window != 0)
    fail("window edges do not form whole windows of ", window, " frames");
  std::vector<Pose> traj{Pose::Identity()};
  // Edge (p, 0): T_t_{t+p}, points of t+p into t.
  const auto edge_p0 = [&](size_t first, int p) {
    return edges[first + static_cast<size_t>(pose_edge_index(p, 0, window))].T_to_from;
  };
  for (size_t first = 0; first < edges.size(); first += per_window) traj.push_back(traj.back() * edge_p0(first, 1));
  const size_t last = edges.size() - per_window;
  const Pose T_world_t0 = traj[traj.size() - 2];
  for (int p = 2; p < window; ++p) traj.push_back(T_world_t0 * edge_p0(last, p));
  return traj;
}

}  // namespace nb
