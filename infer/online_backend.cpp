#include "infer/online_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "backend/pose_graph/relative_pose_error.h"
#include "nb/base/error.h"

namespace nb {
namespace {

bool finite(const Pose& T) { return T.matrix().allFinite(); }

// The largest rotation error of the loop's edges at the current estimate, in degrees.
double rotation_error_deg(const AcceptedLoop& loop, const std::map<int, Pose>& poses) {
  double worst = 0;
  for (const posegraph::Edge& e : loop.edges)
    worst = std::max(worst, posegraph::relative_pose_error(e.T_from_to, poses.at(e.from), poses.at(e.to)).tail<3>().norm());
  return worst * 180 / M_PI;
}

}  // namespace

OnlineResult optimise_online(const posegraph::PoseGraph& odometry, const std::vector<AcceptedLoop>& loops,
                             const posegraph::OptimiserOptions& options,
                             const std::function<void(const OnlineSolve&)>& on_solve) {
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
    for (const auto& [id, T] : seen.nodes)
      if (!finite(T)) fail("online back-end: node ", id, " is not finite before the solve at frame ", loop.frame);
    for (const posegraph::Edge& e : seen.edges)
      if (!finite(e.T_from_to) || !e.information.allFinite())
        fail("online back-end: edge ", e.from, " -> ", e.to, " is not finite (solve at frame ", loop.frame, ")");
    const double start_rotation_deg = rotation_error_deg(loop, seen.nodes);
    const bool warm = options.init == posegraph::Initialisation::automatic && !out.solves.empty() &&
                      start_rotation_deg <= kWarmStartMaxRotationDeg;
    posegraph::OptimiserOptions solve_options = options;
    if (warm) solve_options.init = posegraph::Initialisation::odometry;  // the poses as given
    const auto t0 = std::chrono::steady_clock::now();
    out.last = posegraph::optimise(seen, solve_options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& [id, T] : seen.nodes)
      if (!finite(T)) fail("online back-end: the solve at frame ", loop.frame, " gave a non-finite pose at node ", id);
    size_t loop_edges = 0;
    for (const posegraph::Edge& e : seen.edges) loop_edges += e.kind == posegraph::EdgeKind::loop;
    out.solves.push_back({loop.frame, seen.nodes.size(), loop_edges, s, start_rotation_deg, warm, out.last.iterations});
    if (on_solve) on_solve(out.solves.back());
    // Later frames keep their odometry relative to the last optimised frame, taken from the odometry
    // itself: composing the corrections of every solve would double the rotations' round-off each time.
    const Pose& T_odo_frame = odometry.nodes.at(loop.frame);
    for (auto& [id, T] : poses)
      T = id <= loop.frame ? seen.nodes.at(id) : seen.nodes.at(loop.frame) * (T_odo_frame.inverse() * odometry.nodes.at(id));
  }
  return out;
}

}  // namespace nb
