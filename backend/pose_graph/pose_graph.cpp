#include "backend/pose_graph/pose_graph.h"

#include <cstdlib>

#include "nb/base/error.h"

namespace nb::posegraph {

std::set<int> PoseGraph::gauge() const {
  if (!fixed.empty()) return fixed;
  if (nodes.empty()) return {};
  return {nodes.begin()->first};
}

void PoseGraph::validate() const {
  if (nodes.empty()) fail("pose graph has no nodes");
  for (int id : fixed)
    if (!nodes.count(id)) fail("FIX names node ", id, ", which does not exist");
  for (size_t k = 0; k < edges.size(); ++k) {
    const Edge& e = edges[k];
    if (!nodes.count(e.from) || !nodes.count(e.to))
      fail("edge ", k, " (", e.from, " -> ", e.to, ") names a node that does not exist");
    if (e.from == e.to) fail("edge ", k, " connects node ", e.from, " to itself");
  }
}

EdgeKind edge_kind_by_ids(int from, int to, int local_window) {
  return std::abs(from - to) > local_window ? EdgeKind::loop : EdgeKind::local;
}

std::vector<Pose> poses_in_id_order(const PoseGraph& graph) {
  std::vector<Pose> poses;
  poses.reserve(graph.nodes.size());
  for (const auto& [id, T] : graph.nodes) poses.push_back(T);
  return poses;
}

}  // namespace nb::posegraph
