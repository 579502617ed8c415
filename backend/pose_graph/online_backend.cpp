#include "backend/pose_graph/online_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "backend/pose_graph/relative_pose_error.h"
#include "nb/base/error.h"
#include "nb/base/seconds_since.h"

namespace nb {
namespace {

bool finite(const Pose& T) { return T.matrix().allFinite(); }

// The largest rotation error of the loop's edges at the current estimate, in degrees.
double rotation_error_deg(const AcceptedLoop& loop, const std::map<int, Pose>& poses) {
  double worst = 0;
  for (const posegraph::Edge& e : loop.edges)
    worst =
        std::max(worst, posegraph::relative_pose_error(e.T_from_to, poses.at(e.from), poses.at(e.to)).tail<3>().norm());
  return worst * 180 / M_PI;
}

void check_loop(const AcceptedLoop& loop, int last) {
  if (loop.frame <= last)
    fail("online back-end: loops must be in increasing frame order (", loop.frame, " after ", last, ")");
  for (const posegraph::Edge& e : loop.edges)
    if (e.from > loop.frame || e.to > loop.frame)
      fail("online back-end: a loop edge of frame ", loop.frame, " reaches frame ", std::max(e.from, e.to));
}

// The frames up to `frame` and the edges among them; index[k]: the graph edge of seen edge k.
struct SeenGraph {
  posegraph::PoseGraph graph;
  std::vector<size_t> index;
};

SeenGraph frames_up_to(const posegraph::PoseGraph& all, int frame) {
  SeenGraph seen;
  seen.graph.fixed = all.fixed;
  for (const auto& [id, T] : all.nodes) {
    if (id > frame) break;
    if (!finite(T)) fail("online back-end: node ", id, " is not finite before the solve at frame ", frame);
    seen.graph.nodes[id] = T;
  }
  for (size_t k = 0; k < all.edges.size(); ++k) {
    const posegraph::Edge& e = all.edges[k];
    if (e.from > frame || e.to > frame) continue;
    if (!finite(e.T_from_to) || !e.information.allFinite())
      fail("online back-end: edge ", e.from, " -> ", e.to, " is not finite (solve at frame ", frame, ")");
    seen.graph.edges.push_back(e);
    seen.index.push_back(k);
  }
  return seen;
}

}  // namespace

OnlineResult optimise_online(const posegraph::PoseGraph& odometry, const std::vector<AcceptedLoop>& loops,
                             const posegraph::OptimiserOptions& options, WarmSolve warm_solve,
                             const std::function<void(const OnlineSolve&)>& on_solve) {
  OnlineResult out;
  out.graph = odometry;
  std::map<int, Pose>& poses = out.graph.nodes;  // current estimate of every frame
  std::vector<bool> off;                         // per graph edge: switched off by the last solve
  int last = -1;
  for (const AcceptedLoop& loop : loops) {
    check_loop(loop, last);
    last = loop.frame;
    out.graph.edges.insert(out.graph.edges.end(), loop.edges.begin(), loop.edges.end());
    off.resize(out.graph.edges.size(), false);
    SeenGraph seen = frames_up_to(out.graph, loop.frame);
    OnlineSolve solve{loop.frame, seen.graph.nodes.size()};
    solve.start_rotation_deg = rotation_error_deg(loop, seen.graph.nodes);
    solve.warm = options.init == posegraph::Initialisation::automatic && !out.solves.empty() &&
                 solve.start_rotation_deg <= kWarmStartMaxRotationDeg;
    posegraph::OptimiserOptions solve_options = options;
    std::vector<bool> loops_off;
    if (solve.warm) {
      solve_options.init = posegraph::Initialisation::odometry;  // the poses as given
      if (warm_solve == WarmSolve::light) {
        if (options.robust == posegraph::RobustKernel::huber) solve_options.anneal = false;
        for (size_t k : seen.index) loops_off.push_back(off[k]);
        solve.loops_kept_off = static_cast<int>(std::count(loops_off.begin(), loops_off.end(), true));
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    out.last = posegraph::optimise(seen.graph, solve_options, loops_off);
    solve.time_s = seconds_since(t0);
    for (const auto& [id, T] : seen.graph.nodes)
      if (!finite(T)) fail("online back-end: the solve at frame ", loop.frame, " gave a non-finite pose at node ", id);
    std::fill(off.begin(), off.end(), false);
    for (const posegraph::RejectedLoop& r : out.last.rejected_loops) off[seen.index[r.edge]] = true;
    for (const posegraph::Edge& e : seen.graph.edges) solve.loop_edges += e.kind == posegraph::EdgeKind::loop;
    solve.iterations = out.last.iterations;
    solve.loops_off = static_cast<int>(out.last.rejected_loops.size());
    out.solves.push_back(solve);
    if (on_solve) on_solve(out.solves.back());
    // Later frames keep their odometry relative to the last optimised frame, taken from the odometry
    // itself: composing the corrections of every solve would double the rotations' round-off each time.
    const Pose& T_odo_frame = odometry.nodes.at(loop.frame);
    for (auto& [id, T] : poses)
      T = id <= loop.frame ? seen.graph.nodes.at(id)
                           : seen.graph.nodes.at(loop.frame) * (T_odo_frame.inverse() * odometry.nodes.at(id));
  }
  return out;
}

}  // namespace nb
