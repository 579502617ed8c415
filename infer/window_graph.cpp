#include "infer/window_graph.h"

#include <algorithm>

#include "nb/base/error.h"
#include "nb/eval/edge_sigmas.h"
#include "nb/geometry/window_edges.h"

namespace nb {

Mat6 EdgeNoise::information() const {
  Vec6 sigma;
  sigma << Eigen::Vector3d::Constant(trans_sigma_m), Eigen::Vector3d::Constant(rot_sigma_rad);
  return information_from_sigmas(sigma, "edge noise");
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
  posegraph::PoseGraph graph;
  const std::vector<Pose> chain = chain_window_odometry(edges, window);
  for (size_t k = 0; k < chain.size(); ++k) graph.nodes[static_cast<int>(k)] = chain[k];
  for (const WindowEdge& w : edges) graph.edges.push_back(graph_edge(w, information, posegraph::EdgeKind::local));
  graph.fixed = {0};
  graph.validate();
  return graph;
}

posegraph::PoseGraph build_tracking_graph(const std::vector<WindowEdge>& edges, const Mat6& information) {
  posegraph::PoseGraph graph;
  graph.nodes[0] = Pose::Identity();
  std::vector<WindowEdge> sorted = edges;
  std::sort(sorted.begin(), sorted.end(), [](const WindowEdge& a, const WindowEdge& b) { return a.to < b.to; });
  for (size_t k = 0; k < sorted.size(); ++k) {
    const WindowEdge& w = sorted[k];
    if (w.to != static_cast<int>(k) + 1 || w.from < 0 || w.from >= w.to)
      fail("build_tracking_graph: edge (", w.from, ", ", w.to, ") where one edge into frame ", k + 1,
           " from an earlier frame belongs");
    graph.nodes[w.to] = graph.nodes.at(w.from) * w.T_to_from.inverse();
    graph.edges.push_back(graph_edge(w, information, posegraph::EdgeKind::local));
  }
  graph.fixed = {0};
  graph.validate();
  return graph;
}

}  // namespace nb
