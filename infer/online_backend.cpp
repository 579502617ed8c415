#include "infer/online_backend.h"

#include <chrono>

#include "nb/base/error.h"

namespace nb {

OnlineResult optimise_online(const posegraph::PoseGraph& odometry, const std::vector<AcceptedLoop>& loops,
                             const posegraph::OptimiserOptions& options) {
  OnlineResult out;
  out.graph = odometry;
  std::map<int, Pose>& poses = out.graph.nodes;  // current estimate of every frame
  int last = -1;
  for (const AcceptedLoop& loop : loops) {
    if (loop.frame <= last) fail("online back-end: loops must be in increasing frame order (", loop.frame, " after ", last, ")");
    last = loop.frame;
    out.graph.edges.insert(out.graph.edges.end(), loop.edges.begin(), loop.edges.end());
    posegraph::PoseGraph seen;  // the frames up to the loop and the edges among them
    seen.fixed = odometry.fixed;
    for (const auto& [id, T] : poses)
      if (id <= loop.frame) seen.nodes[id] = T;
    for (const posegraph::Edge& e : out.graph.edges)
      if (e.from <= loop.frame && e.to <= loop.frame) seen.edges.push_back(e);
    for (const posegraph::Edge& e : loop.edges)
      if (e.from > loop.frame || e.to > loop.frame) fail("online back-end: a loop edge of frame ", loop.frame, " reaches frame ", std::max(e.from, e.to));
    const auto t0 = std::chrono::steady_clock::now();
    out.last = posegraph::optimise(seen, options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    size_t loop_edges = 0;
    for (const posegraph::Edge& e : seen.edges) loop_edges += e.kind == posegraph::EdgeKind::loop;
    out.solves.push_back({loop.frame, seen.nodes.size(), loop_edges, s});
    // Later frames keep their odometry relative to the last optimised frame.
    const Pose correction = seen.nodes.at(loop.frame) * poses.at(loop.frame).inverse();
    for (auto& [id, T] : poses) T = id <= loop.frame ? seen.nodes.at(id) : correction * T;
  }
  return out;
}

}  // namespace nb
