#include "infer/crossed_windows.h"

#include "infer/window_graph.h"

namespace nb {

std::vector<posegraph::Edge> crossed_loop_edges(const std::vector<WindowEdge>& edges, const Mat6& information) {
  std::vector<posegraph::Edge> out;
  for (const WindowEdge& w : edges)
    if (joins_crossed_places(w)) out.push_back(graph_edge(w, information, posegraph::EdgeKind::loop));
  return out;
}

}  // namespace nb
