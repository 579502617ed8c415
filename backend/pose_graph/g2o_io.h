// g2o pose-graph files: VERTEX_SE3:QUAT, EDGE_SE3:QUAT (information upper triangle, 21 numbers in
// g2o's [x y z qx qy qz] order) and FIX. Other tags are skipped and counted.
#pragma once
#include <map>
#include <string>

#include "backend/pose_graph/pose_graph.h"

namespace nb::posegraph {

struct G2oReadResult {
  PoseGraph graph;
  std::map<std::string, int> skipped;  // tag -> lines skipped
  int skipped_total() const;
};

// Malformed lines, duplicate vertices, edges to unknown vertices, non-finite or implausible numbers
// (nb/io/pose_checks.h; information with a non-positive diagonal or an entry beyond 1e12) raise nb::Error
// with file:line.
// Edge kinds come from edge_kind_by_ids(i, j, local_window).
G2oReadResult read_g2o(const std::string& path, int local_window = 1);
// Written atomically, full double precision, vertices in id order, then edges, then FIX lines.
void write_g2o(const std::string& path, const PoseGraph& graph);

}  // namespace nb::posegraph
