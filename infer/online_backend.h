// The back-end as the paper runs it: frames join the global pose graph one by one and the graph of the
// frames seen so far is optimised whenever a loop is accepted; the frames after it continue from the
// optimised pose by their odometry.
#pragma once
#include <functional>
#include <vector>

#include "backend/pose_graph/optimiser.h"

namespace nb {

struct AcceptedLoop {
  int frame = 0;                       // the frame at which the loop was accepted (its later frame)
  std::vector<posegraph::Edge> edges;  // its loop edges, all between frames <= frame
};

struct OnlineSolve {
  int frame = 0;
  size_t nodes = 0, loop_edges = 0;
  double time_s = 0;
};

struct OnlineResult {
  posegraph::PoseGraph graph;  // every node and edge, nodes at the final estimate
  std::vector<OnlineSolve> solves;
  posegraph::OptimiserReport last;  // the report of the last solve (none: default)
};

// odometry: the windowed graph with nodes at the chained odometry and local edges only; loops in
// increasing frame order. on_solve, if given, hears of each solve as soon as it is done (progress).
OnlineResult optimise_online(const posegraph::PoseGraph& odometry, const std::vector<AcceptedLoop>& loops,
                             const posegraph::OptimiserOptions& options,
                             const std::function<void(const OnlineSolve&)>& on_solve = {});

}  // namespace nb
