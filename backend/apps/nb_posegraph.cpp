// nb_posegraph: optimise a g2o SE(3) pose graph (odometry or chordal start, optional robust loops),
// write the optimised graph, a KITTI trajectory and a JSON report.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <set>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "backend/pose_graph/report_json.h"
#include "nb/app/app.h"
#include "nb/io/path_checks.h"
#include "nb/io/pose_io.h"

namespace {

// Flags as given; the optimiser settings among them override --config (or the built-in defaults).
struct Options {
  std::string input, output, kitti, json, config;
  std::string init, robust, robust_on, trust_region;
  double robust_scale = 0, anneal_factor = 0, reject_chi2 = 0;
  bool no_anneal = false, reject_loops = false, verbose = false;
  int max_iters = 0;
  int local_window = 1;
};

nb::posegraph::OptimiserOptions optimiser_options(const Options& o, const CLI::App& cli) {
  using namespace nb::posegraph;
  OptimiserOptions opt = o.config.empty() ? OptimiserOptions{} : read_optimiser_options(o.config);
  auto given = [&](const char* flag) { return cli.count(flag) > 0; };
  if (given("--init")) opt.init = parse_initialisation(o.init);
  if (given("--trust-region")) opt.trust_region = parse_trust_region(o.trust_region);
  if (given("--robust")) opt.robust = parse_robust_kernel(o.robust);
  if (given("--robust-scale")) opt.robust_scale = o.robust_scale;
  if (given("--robust-on")) opt.robust_on = parse_robust_on(o.robust_on);
  if (o.no_anneal) opt.anneal = false;
  if (given("--anneal-factor")) opt.anneal_factor = o.anneal_factor;
  if (o.reject_loops) opt.reject_outlier_loops = true;
  if (given("--reject-chi2")) opt.reject_chi2 = o.reject_chi2;
  if (given("--max-iters")) opt.max_iterations = o.max_iters;
  opt.threads = nb::app_threads();
  opt.verbose = o.verbose;
  return opt;
}

// No edge touches a free node (no edges, one vertex, every vertex fixed): nothing can move, and Ceres
// would report a meaningless iteration count.
bool nothing_to_optimise(const nb::posegraph::PoseGraph& graph) {
  const std::set<int> gauge = graph.gauge();
  for (const nb::posegraph::Edge& e : graph.edges)
    if (!gauge.count(e.from) || !gauge.count(e.to)) return false;
  return true;
}

int run(const Options& o, const CLI::App& cli) {
  using namespace nb::posegraph;
  nb::check_outputs({{"--input", o.input}, {"--config", o.config}},
                    {{"--output", o.output}, {"--kitti", o.kitti}, {"--json", o.json}});
  G2oReadResult in = read_g2o(o.input, o.local_window);
  for (const auto& [tag, count] : in.skipped)
    std::cerr << "nb_posegraph: warning: " << o.input << ": skipped " << count << " '" << tag << "' line(s)\n";
  PoseGraph& graph = in.graph;

  const OptimiserOptions opt = optimiser_options(o, cli);
  OptimiserReport report;
  if (nothing_to_optimise(graph)) {
    report.nodes = graph.nodes.size(), report.edges = graph.edges.size();
    report.initial_chi2 = report.init_chi2 = report.final_chi2 = graph_chi2(graph);
    report.termination = "nothing_to_optimise";
    std::printf(
        "nothing to optimise: %zu nodes, %zu edges, %zu fixed; no edge moves a free node, so the outputs "
        "are the input unchanged\n",
        graph.nodes.size(), graph.edges.size(), graph.gauge().size());
  } else {
    report = optimise(graph, opt);
  }
  if (report.projected_information > 0)
    std::cerr << "nb_posegraph: warning: " << report.projected_information
              << " information matrices were not positive semi-definite; projected to the PSD cone\n";

  size_t loops = 0;
  for (const Edge& e : graph.edges) loops += e.kind == EdgeKind::loop;
  const std::string init = opt.init == Initialisation::automatic && report.termination != "nothing_to_optimise"
                               ? "auto -> " + initialisation_name(report.init)
                               : initialisation_name(opt.init);
  std::printf("%zu nodes, %zu edges (%zu loops, local window %d), init %s\n", report.nodes, report.edges, loops,
              o.local_window, init.c_str());
  std::printf("chi2 %.6g -> %.6g in %d iterations (%d solves), %.3f s, %s\n", report.initial_chi2, report.final_chi2,
              report.iterations, report.solves, report.time_s, report.termination.c_str());
  for (const RejectedLoop& l : report.rejected_loops)
    std::printf("rejected loop %d -> %d (edge %zu), chi2 %.4g\n", l.from, l.to, l.edge, l.chi2);

  if (!o.output.empty()) {
    // Rejected loops are switched off: the written graph leaves them out.
    std::vector<bool> drop(graph.edges.size(), false);
    for (const RejectedLoop& l : report.rejected_loops) drop[l.edge] = true;
    PoseGraph out = graph;
    out.edges.clear();
    for (size_t k = 0; k < graph.edges.size(); ++k)
      if (!drop[k]) out.edges.push_back(graph.edges[k]);
    write_g2o(o.output, out);
  }
  if (!o.kitti.empty()) nb::write_kitti_poses(o.kitti, poses_in_id_order(graph));
  if (!o.json.empty()) write_report_json(o.json, report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Optimise an SE(3) pose graph (g2o VERTEX_SE3:QUAT / EDGE_SE3:QUAT / FIX) with Ceres", "nb_posegraph"};
  Options o;
  cli.add_option("--input", o.input, "Input g2o file")->required();
  cli.add_option("--output", o.output, "Optimised g2o file (rejected loops left out)");
  cli.add_option("--config", o.config,
                 "Optimiser settings (YAML, as configs/posegraph.yaml); the flags below override");
  cli.add_option("--init", o.init,
                 "Initial poses: auto (chordal where the graph has loops, unless the given poses fit better) | "
                 "odometry (as in the file) | chordal")
      ->check(CLI::IsMember({"auto", "odometry", "chordal"}));
  cli.add_option("--robust", o.robust, "Robust kernel: none | huber | cauchy")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  cli.add_option("--robust-scale", o.robust_scale, "Kernel scale in units of |L^T e| = sqrt(edge chi2)")
      ->check(CLI::PositiveNumber);
  cli.add_option("--robust-on", o.robust_on, "Edges with the kernel: loops | all")
      ->check(CLI::IsMember({"loops", "all"}));
  cli.add_flag("--no-anneal", o.no_anneal, "Use the kernel at its final scale from the start (no annealing)");
  cli.add_option("--anneal-factor", o.anneal_factor, "Kernel scale divided by this per annealing stage")
      ->check(CLI::Range(1.01, 1e6));
  cli.add_flag("--reject-loops", o.reject_loops, "Switch off loops whose chi2 stays above --reject-chi2, re-optimise");
  cli.add_option("--reject-chi2", o.reject_chi2, "Chi2 above which a loop is an outlier (default: 99.9% of chi2(6))")
      ->check(CLI::PositiveNumber);
  cli.add_option("--local-window", o.local_window,
                 "Edges with |i - j| <= W are local, others loops (W = N - 1 for windows of N frames)")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--trust-region", o.trust_region, "lm | dogleg")->check(CLI::IsMember({"lm", "dogleg"}));
  cli.add_option("--max-iters", o.max_iters, "Ceres iterations per solve")->check(CLI::PositiveNumber);
  cli.add_option("--kitti", o.kitti, "Optimised poses in id order as a KITTI trajectory");
  cli.add_option("--json", o.json, "Report: nodes, edges, initial_chi2, final_chi2, iterations, time_s, ...");
  cli.add_flag("--verbose", o.verbose, "Ceres progress per iteration");
  return nb::run_app(cli, argc, argv, [&] { return run(o, cli); });
}
