#include "infer/crossed_windows.h"

namespace nb {

std::vector<posegraph::Edge> crossed_loop_edges(const std::vector<WindowEdge>& edges, const Mat6& information) {
  std::vector<posegraph::Edge> out;
  for (const WindowEdge& w : edges) {
    if ((w.from == w.window) == (w.to == w.window)) continue;  // both ends in one place
    posegraph::Edge e;
    e.from = w.from;
    e.to = w.to;
    e.T_from_to = w.T_to_from.inverse();
    e.information = information;
    e.kind = posegraph::EdgeKind::loop;
    out.push_back(e);
  }
  return out;
}

}  // namespace nb
