// The pose graph: nodes (id -> T_world_node) and relative-pose edges (T_from_to, 6x6 information in
// [translation; rotation] order as g2o and nb::se3::log), each edge marked local (odometry) or loop.
#pragma once
#include <map>
#include <set>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb::posegraph {

enum class EdgeKind { local, loop };

struct Edge {
  int from = 0;
  int to = 0;
  Pose T_from_to = Pose::Identity();    // measured relative pose: points of node `to` into node `from`
  Mat6 information = Mat6::Identity();  // Omega of e = log(T_from_to^-1 T_world_from^-1 T_world_to), [t; w] order
  EdgeKind kind = EdgeKind::local;
};

struct PoseGraph {
  std::map<int, Pose> nodes;  // id -> T_world_node, ordered by id
  std::vector<Edge> edges;
  std::set<int> fixed;  // FIX ids; when empty the optimiser fixes the first (lowest) id

  // The gauge: the FIX ids, or the lowest id when there are none.
  std::set<int> gauge() const;
  // Throws nb::Error if an edge names a missing node or the graph has no nodes.
  void validate() const;
};

// The loop rule for files that do not say an edge's kind (g2o): an edge is a loop when its ids are
// more than `local_window` apart (|i - j| > local_window), local otherwise. local_window = N - 1 for a
// front-end with windows of N frames (all pairs in a window are local edges).
EdgeKind edge_kind_by_ids(int from, int to, int local_window);

// Poses in id order (for KITTI output).
std::vector<Pose> poses_in_id_order(const PoseGraph& graph);

}  // namespace nb::posegraph
