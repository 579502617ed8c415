#include "backend/pose_graph/optimiser.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>
#include <unordered_map>

#include "backend/pose_graph/chordal_init.h"
#include "backend/pose_graph/information.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "backend/pose_graph/se3_manifold.h"
#include "nb/base/error.h"
#include "nb/base/seconds_since.h"

namespace nb::posegraph {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Everything the solves share: parameter blocks, one cost per edge, the shared robust loss.
struct SolverState {
  std::vector<std::array<double, kPoseAmbientSize>> params;
  std::unordered_map<int, size_t> index;                 // node id -> params index
  std::vector<std::unique_ptr<RelativePoseCost>> costs;  // owned here, one per edge
  std::vector<ceres::ResidualBlockId> blocks;            // nullptr while the edge is not in the problem
  std::vector<bool> robust;                              // edge gets the robust loss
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
  double chi2_of_active_edges(const PoseGraph& g) const {
    double sum = 0;
    for (size_t k = 0; k < blocks.size(); ++k)
      if (blocks[k]) sum += chi2(g, k);
    return sum;
  }
};

// One whitened cost per edge and which edges get the kernel. Whitening needs PSD information: it is
// projected on a copy of the edges, the caller's graph keeps its own.
void make_costs(const PoseGraph& graph, const OptimiserOptions& o, SolverState& state, OptimiserReport& report) {
  PoseGraph psd;
  psd.edges = graph.edges;
  report.projected_information = project_information_to_psd(psd);
  state.costs.reserve(psd.edges.size());
  for (const Edge& e : psd.edges) {
    state.costs.push_back(std::make_unique<RelativePoseCost>(e.T_from_to, whitening_factor(e.information)));
    state.robust.push_back(o.robust != RobustKernel::none &&
                           (o.robust_on == RobustOn::all || e.kind == EdgeKind::loop));
  }
  state.blocks.assign(psd.edges.size(), nullptr);
}

// e^T Omega e of every edge at the poses in state; a non-finite one is an error (Ceres would stop without a
// word, and the annealing schedule cannot start from it).
std::vector<double> edge_chi2s(const PoseGraph& graph, const SolverState& state, const char* where) {
  std::vector<double> chi2(graph.edges.size());
  for (size_t k = 0; k < chi2.size(); ++k) {
    chi2[k] = state.chi2(graph, k);
    if (!std::isfinite(chi2[k]))
      fail("edge ", k, " (", graph.edges[k].from, " -> ", graph.edges[k].to, ") has a non-finite residual ", where,
           " (non-finite poses or information?)");
  }
  return chi2;
}

double sum_kept(const std::vector<double>& chi2, const std::vector<bool>& left_out) {
  double sum = 0;
  for (size_t k = 0; k < chi2.size(); ++k)
    if (!left_out[k]) sum += chi2[k];
  return sum;
}

// What the start leaves out: per edge, and whether it came from the robust chordal start.
struct Start {
  std::vector<bool> left_out;
  bool robust_chordal = false;
};

// Loads the start into state (and graph.nodes) and says what it leaves out. Chordal: robust (loops
// that contradict it left out) when the objective is robust or rejects loops, since one false loop
// bends a least-squares start everywhere. Auto: chordal when the graph has loops, unless the poses as
// given fit the edges it keeps better (a warm start). Odometry: the poses as given. With rejection the
// loops_off are left out as well.
Start initialise(PoseGraph& graph, const OptimiserOptions& o, const std::vector<bool>& loops_off, SolverState& state,
                 OptimiserReport& report) {
  state.load_poses(graph);
  std::vector<double> chi2 = edge_chi2s(graph, state, "at the poses as given");
  report.init_chi2 = std::accumulate(chi2.begin(), chi2.end(), 0.0);
  Start start{std::vector<bool>(graph.edges.size(), false)};
  const bool has_loops =
      std::any_of(graph.edges.begin(), graph.edges.end(), [](const Edge& e) { return e.kind == EdgeKind::loop; });
  report.init =
      o.init == Initialisation::automatic ? (has_loops ? Initialisation::chordal : Initialisation::odometry) : o.init;
  if (report.init == Initialisation::chordal) {
    const std::map<int, Pose> given_nodes = graph.nodes;
    // The chordal start is not the optimum: true loops there sit up to a few times above their chi2 at
    // the optimum, and leaving those out bends the start more (KITTI-00 windowed: 25 -> 260 in four
    // rounds at reject_chi2), so only loops ten times above it are left out.
    start.robust_chordal = o.robust != RobustKernel::none || o.reject_outlier_loops;
    if (start.robust_chordal)
      start.left_out = robust_chordal_initialisation(graph, 10 * o.reject_chi2, o.reject_rounds);
    else
      chordal_initialisation(graph);
    state.load_poses(graph);
    std::vector<double> chordal = edge_chi2s(graph, state, "at the chordal start");
    if (o.init == Initialisation::automatic && !(sum_kept(chordal, start.left_out) < sum_kept(chi2, start.left_out))) {
      graph.nodes = given_nodes;
      state.load_poses(graph);
      report.init = Initialisation::odometry;
    } else {
      chi2 = std::move(chordal);
    }
  }
  if (o.reject_outlier_loops)
    for (size_t k = 0; k < loops_off.size(); ++k)
      if (loops_off[k] && graph.edges[k].kind == EdgeKind::loop) start.left_out[k] = true;
  report.initial_chi2 = std::accumulate(chi2.begin(), chi2.end(), 0.0);
  report.left_out_at_start = static_cast<int>(std::count(start.left_out.begin(), start.left_out.end(), true));
  return start;
}

// The Ceres problem: pose blocks on the SE(3) manifold, the gauge fixed, every edge's residual but the
// loops the start left out when they are to be rejected (the rejection rounds take back those that fit).
void build_problem(const PoseGraph& graph, const OptimiserOptions& o, const std::vector<bool>& left_out,
                   SolverState& state) {
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = o.reject_outlier_loops;
  state.problem = std::make_unique<ceres::Problem>(problem_options);
  for (auto& p : state.params) state.problem->AddParameterBlock(p.data(), kPoseAmbientSize, &state.manifold);
  for (int id : graph.gauge()) state.problem->SetParameterBlockConstant(state.pose_of(id));
  for (size_t k = 0; k < graph.edges.size(); ++k)
    if (!(o.reject_outlier_loops && left_out[k])) state.add_edge(graph, k);
}

ceres::Solver::Options solver_options(const OptimiserOptions& o) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver.trust_region_strategy_type =
      o.trust_region == TrustRegion::dogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  solver.max_num_iterations = o.max_iterations;
  solver.function_tolerance = o.function_tolerance;
  solver.num_threads = std::max(1, o.threads);
  solver.minimizer_progress_to_stdout = o.verbose;
  solver.logging_type = o.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  return solver;
}

void solve(const ceres::Solver::Options& solver, SolverState& state, OptimiserReport& report) {
  ceres::Solver::Summary summary;
  ceres::Solve(solver, state.problem.get(), &summary);
  if (solver.minimizer_progress_to_stdout) std::cout << summary.FullReport() << "\n";
  if (summary.termination_type == ceres::FAILURE) fail("Ceres failed: ", summary.message);
  report.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
  ++report.solves;
  report.termination = lower(ceres::TerminationTypeToString(summary.termination_type));
}

// With rejection from the robust chordal start loops get no kernel: the loops it is for are switched
// off already, and a kernel would stretch true loops past the rejection threshold, where the rejection
// rounds (no outlier left to compare them with) would switch them off.
void drop_loop_kernels_for_rejection(const PoseGraph& graph, const OptimiserOptions& o, const Start& start,
                                     SolverState& state) {
  if (!(o.reject_outlier_loops && start.robust_chordal)) return;
  for (size_t k = 0; k < graph.edges.size(); ++k)
    if (graph.edges[k].kind == EdgeKind::loop) state.robust[k] = false;
}

// One solve at the kernel's scale, or with annealing one per stage, starting where every robust
// residual the start kept is still quadratic (those it left out are outliers from the start).
void solve_with_annealing(const PoseGraph& graph, const OptimiserOptions& o, const Start& start, SolverState& state,
                          OptimiserReport& report) {
  if (std::none_of(state.robust.begin(), state.robust.end(), [](bool r) { return r; }))
    return solve(solver_options(o), state, report);
  std::vector<double> scales = {o.robust_scale};
  if (o.anneal) {
    double largest = 0;
    for (size_t k = 0; k < graph.edges.size(); ++k)
      if (state.robust[k] && !start.left_out[k]) largest = std::max(largest, std::sqrt(state.chi2(graph, k)));
    scales = annealing_scales(largest, o.robust_scale, o.anneal_factor);
  }
  ceres::Solver::Options solver = solver_options(o);
  for (size_t k = 0; k < scales.size(); ++k) {
    state.loss.Reset(make_loss(o.robust, scales[k]).release(), ceres::TAKE_OWNERSHIP);
    // Intermediate stages only need to move towards the next basin, not converge.
    const bool last = k + 1 == scales.size();
    solver.max_num_iterations = last ? o.max_iterations : std::min(o.anneal_stage_iterations, o.max_iterations);
    solve(solver, state, report);
  }
}

// Rounds of update_rejected_loops (robust.h) and re-solves until the set of active loops stops
// changing. The re-solves are plain least squares: a kernel would let the true loops stretch past the
// threshold. Loops the start left out begin switched off.
void reject_outlier_loops(const PoseGraph& graph, const OptimiserOptions& o, SolverState& state,
                          OptimiserReport& report) {
  state.loss.Reset(nullptr, ceres::TAKE_OWNERSHIP);
  const ceres::Solver::Options solver = solver_options(o);
  const size_t n = graph.edges.size();
  std::vector<double> off_chi2(n, 0.0), chi2(n, 0.0);
  std::vector<bool> off(n);
  for (size_t k = 0; k < n; ++k) off[k] = !state.blocks[k];
  for (int round = 0; round < o.reject_rounds; ++round) {
    for (size_t k = 0; k < n; ++k)
      if (graph.edges[k].kind == EdgeKind::loop) chi2[k] = state.chi2(graph, k);
    const std::vector<bool> before = off;
    const bool changed = update_rejected_loops(graph.edges, chi2, o.reject_chi2, off);
    for (size_t k = 0; k < n; ++k) {
      if (off[k] && (!before[k] || round == 0)) off_chi2[k] = chi2[k];
      if (off[k] && !before[k]) state.remove_edge(k);
      if (!off[k] && before[k]) state.add_edge(graph, k);
    }
    if (!changed) break;
    solve(solver, state, report);
  }
  for (size_t k = 0; k < n; ++k)
    if (off[k]) report.rejected_loops.push_back({k, graph.edges[k].from, graph.edges[k].to, off_chi2[k]});
}

}  // namespace

OptimiserReport optimise(PoseGraph& graph, const OptimiserOptions& o, const std::vector<bool>& loops_off) {
  graph.validate();
  if (!loops_off.empty() && loops_off.size() != graph.edges.size())
    fail("optimise: ", loops_off.size(), " loop flags for ", graph.edges.size(), " edges");
  const auto t0 = std::chrono::steady_clock::now();
  OptimiserReport report;
  report.nodes = graph.nodes.size();
  report.edges = graph.edges.size();

  SolverState state;
  make_costs(graph, o, state, report);
  const Start start = initialise(graph, o, loops_off, state, report);
  drop_loop_kernels_for_rejection(graph, o, start, state);
  build_problem(graph, o, start.left_out, state);
  solve_with_annealing(graph, o, start, state, report);
  if (o.reject_outlier_loops) reject_outlier_loops(graph, o, state, report);

  for (auto& [id, T] : graph.nodes) T = parameters_to_pose(state.pose_of(id));
  report.final_chi2 = state.chi2_of_active_edges(graph);
  report.time_s = seconds_since(t0);
  return report;
}

}  // namespace nb::posegraph
