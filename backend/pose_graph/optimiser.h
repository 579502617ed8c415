// Global SE(3) pose-graph optimisation with Ceres: analytic whitened relative-pose costs on an SE(3)
// manifold, gauge nodes fixed, sparse normal Cholesky (SuiteSparse), a chordal or odometry start,
// optional robust kernels with scale annealing, and switching off loop edges that stay outliers.
#pragma once
#include <string>
#include <vector>

#include "backend/pose_graph/optimiser_config.h"
#include "backend/pose_graph/pose_graph.h"

namespace nb::posegraph {

struct RejectedLoop {
  size_t edge = 0;  // index into graph.edges
  int from = 0, to = 0;
  double chi2 = 0;  // e^T Omega e when it was (last) switched off
};

struct OptimiserReport {
  size_t nodes = 0, edges = 0;
  int projected_information = 0;                   // non-PSD information matrices projected to the PSD cone
  double initial_chi2 = 0;                         // sum e^T Omega e over all edges at the start (after initialisation)
  double init_chi2 = 0;                            // the same before initialisation (= initial_chi2 for odometry)
  Initialisation init = Initialisation::odometry;  // the start used (auto resolved)
  int left_out_at_start = 0;                       // loops the start left out (robust chordal start, loops_off)
  double final_chi2 = 0;                           // over the edges still active (rejected loops left out)
  int iterations = 0;                              // Ceres iterations over all solves
  int solves = 0;                                  // annealing stages + re-solves after rejection
  double time_s = 0;                               // initialisation + optimisation wall time
  std::string termination;                         // Ceres termination type of the last solve, lower case
  std::vector<RejectedLoop> rejected_loops;
};

// Optimises graph.nodes in place (edges and information are not changed: non-PSD information is
// projected internally for the whitening). Throws nb::Error for invalid graphs or options.
// loops_off (empty, or one flag per edge): with rejection, loop edges an earlier solve switched off
// begin switched off here too (the rejection rounds switch back on those that fit), so that a solve
// from that solve's estimate need not find its outliers again; ignored without rejection.
OptimiserReport optimise(PoseGraph& graph, const OptimiserOptions& options, const std::vector<bool>& loops_off = {});

}  // namespace nb::posegraph
