#include "infer/window_graph.h"

#include "nb/base/error.h"
#include "nb/geometry/window_edges.h"

namespace nb {

Mat6 EdgeNoise::information() const {
  Vec6 d;
  d << Eigen::Vector3d::Constant(1.0 / (trans_sigma_m * trans_sigma_m)),
      Eigen::Vector3d::Constant(1.0 / (rot_sigma_rad * rot_sigma_rad));
  return d.asDiagonal();
}

posegraph::Edge graph_edge(const WindowEdge& w, const Mat6& information, posegraph::EdgeKind kind) {
  posegraph::Edge e;
  e.from = w.from;
  e.to = w.to;
  e.T_from_to = w.T_to_from.inverse();
  e.information = information;
  e.kind = kind;
  return e;
}

posegraph::PoseGraph build_window_graph(const std::vector<WindowEdge>& edges, int window, const Mat6& information) {
  const size_t per_window = static_cast<size_t>(window) * (window - 1);
  if (edges.empty() || edges.size() % per_window != 0) fail("window edges do not form whole windows of ", window);
  posegraph::PoseGraph graph;
  const std::vector<Pose> chain = chain_window_odometry(edges, window);
  for (size_t k = 0; k < chain.size(); ++k) graph.nodes[static_cast<int>(k)] = chain[k];
  // Frames after the chain's end are reached from the last window's first frame: edge (p, 0) is T_t0_{t0+p}.
  const size_t last = edges.size() - per_window;
  const int t0 = edges[last].window;
  for (size_t e = last; e < edges.size(); ++e)
    if (edges[e].to == t0 && !graph.nodes.count(edges[e].from))
      graph.nodes[edges[e].from] = graph.nodes.at(t0) * edges[e].T_to_from;
  for (const WindowEdge& w : edges) graph.edges.push_back(graph_edge(w, information, posegraph::EdgeKind::local));
  graph.fixed = {0};
  graph.validate();
  return graph;
}

}  // namespace nb
