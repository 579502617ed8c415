#include "backend/pose_graph/optimizer.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <iostream>
#include <unordered_map>

#include "backend/pose_graph/chordal_init.h"
#include "backend/pose_graph/information.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "backend/pose_graph/se3_manifold.h"
#include "nb/app/error.h"

namespace nb::posegraph {

Initialisation parse_initialisation(const std::string& name) {
  if (name == "odometry") return Initialisation::odometry;
  if (name == "chordal") return Initialisation::chordal;
  fail("unknown initialisation '", name, "' (odometry, chordal)");
}

TrustRegion parse_trust_region(const std::string& name) {
  if (name == "lm") return TrustRegion::levenberg_marquardt;
  if (name == "dogleg") return TrustRegion::dogleg;
  fail("unknown trust region '", name, "' (lm, dogleg)");
}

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
  std::vector<ceres::ResidualBlockId> blocks;   // nullptr once removed
  std::vector<bool> robust;                     // edge gets the robust loss
  Se3Manifold manifold;
  ceres::LossFunctionWrapper loss{nullptr, ceres::TAKE_OWNERSHIP};
  std::unique_ptr<ceres::Problem> problem;

  const double* pose_of(int id) const { return params[index.at(id)].data(); }
  double* pose_of(int id) { return params[index.at(id)].data(); }

  // |L^T e|^2 of edge k at the current parameters.
  double chi2(const PoseGraph& g, size_t k) const {
    const Edge& e = g.edges[k];
    const double* p[2] = {pose_of(e.from), pose_of(e.to)};
    Vec6 r;
    costs[k]->Evaluate(p, r.data(), nullptr);
    return r.squaredNorm();
  }
  double total_chi2(const PoseGraph& g) const {
    double sum = 0;
    for (size_t k = 0; k < blocks.size(); ++k)
      if (blocks[k]) sum += chi2(g, k);
    return sum;
  }
};

}  // namespace

OptimizerReport optimize(PoseGraph& graph, const OptimizerOptions& o) {
  graph.validate();
  const auto t0 = std::chrono::steady_clock::now();
  OptimizerReport report;
  report.nodes = graph.nodes.size();
  report.edges = graph.edges.size();

  SolverState P;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = o.reject_outlier_loops;
  P.problem = std::make_unique<ceres::Problem>(problem_options);

  // Costs first so that the chi2 before initialisation can be reported.
  P.costs.reserve(graph.edges.size());
  for (const Edge& e : graph.edges) {
    Mat6 omega = e.information;
    if (!is_positive_semidefinite(omega)) {
      omega = project_to_psd(omega);
      ++report.projected_information;
    }
    P.costs.push_back(std::make_unique<RelativePoseCost>(e.T_i_j, whitening_factor(omega)));
    P.robust.push_back(o.robust != RobustKernel::none && (o.robust_on == RobustOn::all || e.kind == EdgeKind::loop));
  }
  P.blocks.assign(graph.edges.size(), nullptr);
  auto load_params = [&] {
    P.params.resize(graph.nodes.size());
    size_t k = 0;
    for (const auto& [id, T] : graph.nodes) {
      P.index[id] = k;
      pose_to_parameters(T, P.params[k++].data());
    }
  };
  load_params();
  auto all_chi2 = [&] {
    double sum = 0;
    for (size_t k = 0; k < graph.edges.size(); ++k) sum += P.chi2(graph, k);
    return sum;
  };
  report.init_chi2 = all_chi2();
  if (o.init == Initialisation::chordal) {
    chordal_initialization(graph);
    load_params();
  }
  report.initial_chi2 = o.init == Initialisation::chordal ? all_chi2() : report.init_chi2;

  for (auto& p : P.params) P.problem->AddParameterBlock(p.data(), kPoseAmbientSize, &P.manifold);
  for (int id : graph.gauge()) P.problem->SetParameterBlockConstant(P.pose_of(id));
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    const Edge& e = graph.edges[k];
    P.blocks[k] = P.problem->AddResidualBlock(P.costs[k].get(), P.robust[k] ? &P.loss : nullptr,
                                              P.pose_of(e.from), P.pose_of(e.to));
  }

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
  std::string termination;
  auto solve = [&] {
    ceres::Solver::Summary summary;
    ceres::Solve(solver, P.problem.get(), &summary);
    if (o.verbose) std::cout << summary.FullReport() << "\n";
    if (summary.termination_type == ceres::FAILURE) fail("Ceres failed: ", summary.message);
    report.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    ++report.solves;
    termination = lower(ceres::TerminationTypeToString(summary.termination_type));
  };

  // Annealing starts where every robust residual is still quadratic.
  std::vector<double> scales = {o.robust_scale};
  if (o.robust != RobustKernel::none && o.anneal) {
    double largest = 0;
    for (size_t k = 0; k < graph.edges.size(); ++k)
      if (P.robust[k]) largest = std::max(largest, std::sqrt(P.chi2(graph, k)));
    scales = annealing_scales(largest, o.robust_scale, o.anneal_factor);
  }
  for (size_t k = 0; k < scales.size(); ++k) {
    P.loss.Reset(make_loss(o.robust, scales[k]).release(), ceres::TAKE_OWNERSHIP);
    // Intermediate stages only need to move towards the next basin, not converge.
    solver.max_num_iterations = k + 1 < scales.size() ? std::min(o.anneal_stage_iterations, o.max_iterations) : o.max_iterations;
    solve();
  }

  // Switch off the worst loops (above reject_chi2 and within a factor 10 of the largest loop chi2:
  // true loops strained by the outliers fall below once those are gone), re-solve, and switch back on
  // the loops that fit again, until the set of active loops stops changing. The re-solves are plain
  // least squares: a kernel would let the true loops stretch past the threshold.
  if (o.reject_outlier_loops) P.loss.Reset(nullptr, ceres::TAKE_OWNERSHIP);
  std::vector<double> off_chi2(graph.edges.size(), 0.0), chi2(graph.edges.size(), 0.0);
  for (int round = 0; o.reject_outlier_loops && round < o.reject_rounds; ++round) {
    double worst = 0;
    for (size_t k = 0; k < graph.edges.size(); ++k)
      if (graph.edges[k].kind == EdgeKind::loop) {
        chi2[k] = P.chi2(graph, k);
        if (P.blocks[k]) worst = std::max(worst, chi2[k]);
      }
    bool changed = false;
    for (size_t k = 0; k < graph.edges.size(); ++k) {
      if (graph.edges[k].kind != EdgeKind::loop) continue;
      const double c = chi2[k];
      if (P.blocks[k] && c > o.reject_chi2 && c >= 0.1 * worst) {
        P.problem->RemoveResidualBlock(P.blocks[k]);
        P.blocks[k] = nullptr;
        off_chi2[k] = c;
        changed = true;
      } else if (!P.blocks[k] && c <= o.reject_chi2) {
        const Edge& e = graph.edges[k];
        P.blocks[k] = P.problem->AddResidualBlock(P.costs[k].get(), P.robust[k] ? &P.loss : nullptr,
                                                  P.pose_of(e.from), P.pose_of(e.to));
        changed = true;
      }
    }
    if (!changed) break;
    solve();
  }
  for (size_t k = 0; k < graph.edges.size(); ++k)
    if (!P.blocks[k]) report.rejected_loops.push_back({k, graph.edges[k].from, graph.edges[k].to, off_chi2[k]});

  for (auto& [id, T] : graph.nodes) T = parameters_to_pose(P.pose_of(id));
  report.final_chi2 = P.total_chi2(graph);
  report.termination = termination;
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace nb::posegraph
