#include "infer/window_graph.h"

#include "nb/app/error.h"

namespace nb {

Mat6 EdgeNoise::information() const {
  Vec6 d;
  d << Eigen::Vector3d::Constant(1.0 / (trans_sigma_m * trans_sigma_m)),
      Eigen::Vector3d::Constant(1.0 / (rot_sigma_rad * rot_sigma_rad));
  return d.asDiagonal();
}

posegraph::PoseGraph build_window_graph(const std::vector<WindowEdge>& edges, int window, const EdgeNoise& noise) {
  const size_t per_window = static_cast<size_t>(window) * (window - 1);
  if (edges.empty() || edges.size() % per_window != 0) fail("window edges do not form whole windows of ", window);
  posegraph::PoseGraph graph;
  const std::vector<Pose> chain = chain_window_odometry(edges, window);
  for (size_t k = 0; k < chain.size(); ++k) graph.nodes[static_cast<int>(k)] = chain[k];
  // Frames after the chain's end are reached from the last window's first frame: edge (p, 0) is T_t0_{t0+p}.
  const size_t last = edges.size() - per_window;
  const int t0 = edges[last].window;
  for (size_t e = last; e < edges.size(); ++e)
    if (edges[e].j == t0 && !graph.nodes.count(edges[e].i)) graph.nodes[edges[e].i] = graph.nodes.at(t0) * edges[e].T_j_i;
  const Mat6 info = noise.information();
  for (const WindowEdge& w : edges) {
    posegraph::Edge e;
    e.from = w.i;
    e.to = w.j;
    e.T_i_j = w.T_j_i.inverse();
    e.information = info;
    e.kind = posegraph::EdgeKind::local;
    graph.edges.push_back(e);
  }
  graph.fixed = {0};
  graph.validate();
  return graph;
}

}  // namespace nb
