#include "infer/crossed_windows.h"

#include <cmath>

#include "infer/window_graph.h"

namespace nb {

std::vector<posegraph::Edge> crossed_loop_edges(const std::vector<WindowEdge>& edges, const Mat6& information) {
  std::vector<posegraph::Edge> out;
  for (const WindowEdge& w : edges)
    if (joins_crossed_places(w)) out.push_back(graph_edge(w, information, posegraph::EdgeKind::loop));
  return out;
}

std::vector<WindowEdge> crossed_edges_from_loop_pose(int earlier, int later, const Pose& T_earlier_later,
                                                     const std::vector<Pose>& odometry, int N) {
  const auto place = [&](int frame) {
    const int end = std::abs(frame - earlier) < std::abs(frame - later) ? earlier : later;
    const Pose T_end_frame = odometry.at(static_cast<size_t>(end)).inverse() * odometry.at(static_cast<size_t>(frame));
    return end == earlier ? T_end_frame : T_earlier_later * T_end_frame;  // in the earlier frame's camera
  };
  std::vector<WindowEdge> out;
  for (const auto& window : crossed_windows(earlier, later, N))
    for (const auto& [i, j] : pose_edges(N)) {
      WindowEdge e{window.front(), window[static_cast<size_t>(i)], window[static_cast<size_t>(j)], Pose::Identity()};
      if (!joins_crossed_places(e)) continue;
      e.T_to_from = place(e.to).inverse() * place(e.from);
      out.push_back(e);
    }
  return out;
}

}  // namespace nb
