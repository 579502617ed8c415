// Global SE(3) pose-graph optimisation with Ceres: analytic whitened relative-pose costs on an SE(3)
// manifold, gauge nodes fixed, sparse normal Cholesky (SuiteSparse), optional robust kernels with
// scale annealing, and switching off loop edges that stay outliers.
#pragma once
#include <string>
#include <vector>

#include "backend/pose_graph/pose_graph.h"
#include "backend/pose_graph/robust.h"

namespace nb::posegraph {

enum class Initialisation { odometry, chordal };  // odometry = the poses as given (chained odometry)
enum class TrustRegion { levenberg_marquardt, dogleg };
Initialisation parse_initialisation(const std::string& name);  // "odometry", "chordal"
TrustRegion parse_trust_region(const std::string& name);       // "lm", "dogleg"

struct OptimizerOptions {
  Initialisation init = Initialisation::odometry;
  TrustRegion trust_region = TrustRegion::levenberg_marquardt;
  RobustKernel robust = RobustKernel::none;
  double robust_scale = 3.5;   // in units of |L^T e|; 3.5^2 ~ the 95% quantile of chi2 with 6 dof
  RobustOn robust_on = RobustOn::loops;
  bool anneal = true;          // graduated non-convexity on the robust scale (needs robust != none)
  double anneal_factor = 4.0;
  int anneal_stage_iterations = 5;  // Ceres iterations of each stage but the last
  // After optimising, the worst loop edges with e^T Omega e above reject_chi2 (99.9% of chi2 with
  // 6 dof) are switched off and the graph re-optimised; switched-off loops that fit again are
  // switched back on; up to reject_rounds re-solves, without the kernel.
  bool reject_outlier_loops = false;
  double reject_chi2 = 22.46;
  int reject_rounds = 8;
  int max_iterations = 100;    // Ceres iterations per solve (each annealing stage is one solve)
  double function_tolerance = 1e-7;
  int threads = 1;
  bool verbose = false;        // Ceres progress to stdout
};

struct RejectedLoop {
  size_t edge = 0;  // index into graph.edges
  int from = 0, to = 0;
  double chi2 = 0;  // e^T Omega e when it was (last) switched off
};

struct OptimizerReport {
  size_t nodes = 0, edges = 0;
  int projected_information = 0;  // non-PSD information matrices projected to the PSD cone
  double initial_chi2 = 0;        // sum e^T Omega e over all edges at the start (after initialisation)
  double init_chi2 = 0;           // the same before initialisation (= initial_chi2 for odometry)
  double final_chi2 = 0;          // over the edges still active (rejected loops left out)
  int iterations = 0;             // Ceres iterations over all solves
  int solves = 0;                 // annealing stages + re-solves after rejection
  double time_s = 0;              // initialisation + optimisation wall time
  std::string termination;        // Ceres termination type of the last solve, lower case
  std::vector<RejectedLoop> rejected_loops;
};

// Optimises graph.nodes in place (edges and information are not changed: non-PSD information is
// projected internally for the whitening). Throws nb::Error for invalid graphs or options.
OptimizerReport optimize(PoseGraph& graph, const OptimizerOptions& options);

}  // namespace nb::posegraph
