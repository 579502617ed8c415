#include "backend/pose_graph/optimiser.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <iostream>
#include <unordered_map>

#include "backend/pose_graph/chordal_init.h"
#include "backend/pose_graph/information.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "backend/pose_graph/se3_manifold.h"
#include "nb/base/error.h"

namespace nb::posegraph {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Everything the solves share: parameter blocks, one cost per edge, the shared robust loss.
struct SolverState {
  std::vector<std::array<double, kPoseAmbientSize>> params;
  std::unordered_map<int, size_t> index;        // node id -> params index
  std::vector<std::unique_ptr<RelativePoseCost>> costs;  // owned here, one per edge
  std::vector<ceres::ResidualBlockId> blocks;   // nullptr while the edge is not in the problem
  std::vector<bool> robust;                     // edge gets the robust loss
  Se3Manifold manifold;
  ceres::LossFunctionWrapper loss{nullptr, ceres::TAKE_OWNERSHIP};
  std::unique_ptr<ceres::Problem> problem;

  const double* pose_of(int id) const { return params[index.at(id)].data(); }
  double* pose_of(int id) { return params[index.at(id)].data(); }

  void load_poses(const PoseGraph& g) {
    params.resize(g.nodes.size());
    size_t k = 0;
    for (const auto& [id, T] : g.nodes) {
      index[id] = k;
      pose_to_parameters(T, params[k++].data());
    }
  }
  void add_edge(const PoseGraph& g, size_t k) {
    const Edge& e = g.edges[k];
    blocks[k] = problem->AddResidualBlock(costs[k].get(), robust[k] ? &loss : nullptr, pose_of(e.from), pose_of(e.to));
  }
  void remove_edge(size_t k) {
    problem->RemoveResidualBlock(blocks[k]);
    blocks[k] = nullptr;
  }

  // |L^T e|^2 of edge k at the current parameters.
  double chi2(const PoseGraph& g, size_t k) const {
    const Edge& e = g.edges[k];
    const double* p[2] = {pose_of(e.from), pose_of(e.to)};
    Vec6 r;
    costs[k]->Evaluate(p, r.data(), nullptr);
    return r.squaredNorm();
  }
  double chi2_of_all_edges(const PoseGraph& g) const {
    double sum = 0;
    for (size_t k = 0; k < costs.size(); ++k) sum += chi2(g, k);
    return sum;
  }
  double chi2_of_active_edges(const PoseGraph& g) const {
    double sum = 0;
    for (size_t k = 0; k < blocks.size(); ++k)
      if (blocks[k]) sum += chi2(g, k);
    return sum;
  }
};

// One whitened cost per edge and which edges get the kernel. Whitening needs PSD information: it is
// projected on a copy of the edges, the caller's graph keeps its own.
void make_costs(const PoseGraph& graph, const OptimiserOptions& o, SolverState& P, OptimiserReport& report) {
  PoseGraph psd;
  psd.edges = graph.edges;
  report.projected_information = project_information_to_psd(psd);
  P.costs.reserve(psd.edges.size());
  for (const Edge& e : psd.edges) {
    P.costs.push_back(std::make_unique<RelativePoseCost>(e.T_from_to, whitening_factor(e.information)));
    P.robust.push_back(o.robust != RobustKernel::none && (o.robust_on == RobustOn::all || e.kind == EdgeKind::loop));
  }
  P.blocks.assign(psd.edges.size(), nullptr);
}

// Loads the start (chordal or as given) and reports the chi2 before and after that initialisation.
void initialise(PoseGraph& graph, const OptimiserOptions& o, SolverState& P, OptimiserReport& report) {
  P.load_poses(graph);
  report.init_chi2 = P.chi2_of_all_edges(graph);
  report.initial_chi2 = report.init_chi2;
  if (o.init == Initialisation::chordal) {
    chordal_initialisation(graph);
    P.load_poses(graph);
    report.initial_chi2 = P.chi2_of_all_edges(graph);
  }
}

// The Ceres problem: pose blocks on the SE(3) manifold, the gauge fixed, every edge's residual.
void build_problem(const PoseGraph& graph, const OptimiserOptions& o, SolverState& P) {
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = o.reject_outlier_loops;
  P.problem = std::make_unique<ceres::Problem>(problem_options);
  for (auto& p : P.params) P.problem->AddParameterBlock(p.data(), kPoseAmbientSize, &P.manifold);
  for (int id : graph.gauge()) P.problem->SetParameterBlockConstant(P.pose_of(id));
  for (size_t k = 0; k < graph.edges.size(); ++k) P.add_edge(graph, k);
}

ceres::Solver::Options solver_options(const OptimiserOptions& o) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver.trust_region_strategy_type = o.trust_region == TrustRegion::dogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  solver.max_num_iterations = o.max_iterations;
  solver.function_tolerance = o.function_tolerance;
  solver.num_threads = std::max(1, o.threads);
  solver.minimizer_progress_to_stdout = o.verbose;
  solver.logging_type = o.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  return solver;
}

void solve(const ceres::Solver::Options& solver, SolverState& P, OptimiserReport& report) {
  ceres::Solver::Summary summary;
  ceres::Solve(solver, P.problem.get(), &summary);
  if (solver.minimizer_progress_to_stdout) std::cout << summary.FullReport() << "\n";
  if (summary.termination_type == ceres::FAILURE) fail("Ceres failed: ", summary.message);
  report.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
  ++report.solves;
  report.termination = lower(ceres::TerminationTypeToString(summary.termination_type));
}

// One solve at the kernel's scale, or with annealing one per stage, starting where every robust
// residual is still quadratic.
void solve_with_annealing(const PoseGraph& graph, const OptimiserOptions& o, SolverState& P, OptimiserReport& report) {
  std::vector<double> scales = {o.robust_scale};
  if (o.robust != RobustKernel::none && o.anneal) {
    double largest = 0;
    for (size_t k = 0; k < graph.edges.size(); ++k)
      if (P.robust[k]) largest = std::max(largest, std::sqrt(P.chi2(graph, k)));
    scales = annealing_scales(largest, o.robust_scale, o.anneal_factor);
  }
  ceres::Solver::Options solver = solver_options(o);
  for (size_t k = 0; k < scales.size(); ++k) {
    P.loss.Reset(make_loss(o.robust, scales[k]).release(), ceres::TAKE_OWNERSHIP);
    // Intermediate stages only need to move towards the next basin, not converge.
    const bool last = k + 1 == scales.size();
    solver.max_num_iterations = last ? o.max_iterations : std::min(o.anneal_stage_iterations, o.max_iterations);
    solve(solver, P, report);
  }
}

// Switches off the worst loops (above reject_chi2 and within a factor 10 of the largest loop chi2:
// true loops strained by the outliers fall below once those are gone), re-solves, and switches back on
// the loops that fit again, until the set of active loops stops changing. The re-solves are plain
// least squares: a kernel would let the true loops stretch past the threshold.
void reject_outlier_loops(const PoseGraph& graph, const OptimiserOptions& o, SolverState& P, OptimiserReport& report) {
  P.loss.Reset(nullptr, ceres::TAKE_OWNERSHIP);
  const ceres::Solver::Options solver = solver_options(o);
  const size_t n = graph.edges.size();
  std::vector<double> off_chi2(n, 0.0), chi2(n, 0.0);
  for (int round = 0; round < o.reject_rounds; ++round) {
    double worst = 0;
    for (size_t k = 0; k < n; ++k)
      if (graph.edges[k].kind == EdgeKind::loop) {
        chi2[k] = P.chi2(graph, k);
        if (P.blocks[k]) worst = std::max(worst, chi2[k]);
      }
    bool changed = false;
    for (size_t k = 0; k < n; ++k) {
      if (graph.edges[k].kind != EdgeKind::loop) continue;
      const double c = chi2[k];
      if (P.blocks[k] && c > o.reject_chi2 && c >= 0.1 * worst) {
        P.remove_edge(k);
        off_chi2[k] = c;
        changed = true;
      } else if (!P.blocks[k] && c <= o.reject_chi2) {
        P.add_edge(graph, k);
        changed = true;
      }
    }
    if (!changed) break;
    solve(solver, P, report);
  }
  for (size_t k = 0; k < n; ++k)
    if (!P.blocks[k]) report.rejected_loops.push_back({k, graph.edges[k].from, graph.edges[k].to, off_chi2[k]});
}

}  // namespace

OptimiserReport optimise(PoseGraph& graph, const OptimiserOptions& o) {
  graph.validate();
  const auto t0 = std::chrono::steady_clock::now();
  OptimiserReport report;
  report.nodes = graph.nodes.size();
  report.edges = graph.edges.size();

  SolverState P;
  make_costs(graph, o, P, report);
  initialise(graph, o, P, report);
  build_problem(graph, o, P);
  solve_with_annealing(graph, o, P, report);
  if (o.reject_outlier_loops) reject_outlier_loops(graph, o, P, report);

  for (auto& [id, T] : graph.nodes) T = parameters_to_pose(P.pose_of(id));
  report.final_chi2 = P.chi2_of_active_edges(graph);
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace nb::posegraph
