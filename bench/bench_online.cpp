// Online back-end benchmark on the graph of an nb_infer run (its graph.g2o's edges, odometry.txt as the
// start, loops.txt's later frames as the moments of the solves): one solve per accepted loop as
// `nb_infer --online` runs it (warm solves light) against the reference (warm solves full: annealing and
// rejection over every loop each time) and the batch solve; total and largest solve time, final ATE
// (unaligned and 7-DoF) against the ground truth, and a plot of each solve's time against its frame.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/online_backend.h"
#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/eval/eval_plots.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"

namespace {
using namespace nb::posegraph;

// The later frame of each loop in nb_infer's loops.txt ("earlier later score inliers" per line).
std::vector<int> loop_frames(const std::string& path) {
  std::ifstream in(path);
  if (!in) nb::fail("cannot read ", path);
  std::vector<int> frames;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::istringstream ss(line);
    int earlier = 0, later = 0;
    if (!(ss >> earlier >> later) || later <= earlier) nb::fail(path, ":", n, ": expected 'earlier later ...'");
    if (!frames.empty() && later <= frames.back())
      nb::fail(path, ":", n, ": loops must come in increasing later frame");
    frames.push_back(later);
  }
  return frames;
}

// The windowed graph alone at the odometry, and the loop edges grouped by the loop they close: an edge
// belongs to the first loop whose later frame is at or after both its ends.
std::pair<PoseGraph, std::vector<nb::AcceptedLoop>> split(const PoseGraph& graph, const std::vector<nb::Pose>& odometry,
                                                          const std::vector<int>& frames) {
  PoseGraph local;
  local.fixed = graph.fixed;
  for (size_t k = 0; k < odometry.size(); ++k) local.nodes[static_cast<int>(k)] = odometry[k];
  if (local.nodes.size() != graph.nodes.size())
    nb::fail("odometry has ", odometry.size(), " poses, the graph ", graph.nodes.size(), " nodes");
  std::vector<nb::AcceptedLoop> loops(frames.size());
  for (size_t k = 0; k < frames.size(); ++k) loops[k].frame = frames[k];
  for (const Edge& e : graph.edges) {
    if (e.kind == EdgeKind::local) {
      local.edges.push_back(e);
      continue;
    }
    const auto it = std::lower_bound(frames.begin(), frames.end(), std::max(e.from, e.to));
    if (it == frames.end()) nb::fail("loop edge ", e.from, " -> ", e.to, " is after the last loop");
    loops[static_cast<size_t>(it - frames.begin())].edges.push_back(e);
  }
  return {local, loops};
}

struct Row {
  std::string name;
  nb::OnlineResult result;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Online back-end benchmark on an nb_infer run", "bench_online"};
  std::string run, gt_path, plot;
  int window = 3;
  bool with_full = true;
  cli.add_option("--run", run, "nb_infer output folder (graph.g2o, odometry.txt, loops.txt)")->required();
  cli.add_option("--gt", gt_path, "Ground-truth poses (KITTI format)")->required();
  cli.add_option("--window", window,
                 "Edges more than N - 1 frames apart are loops: the front-end's window N, or key-frames + 1 for a "
                 "key-frame tracking run (nb_infer's default: 5)")
      ->check(CLI::Range(2, 64));
  cli.add_option("--plot", plot, "PNG of each solve's time against its frame");
  cli.add_option("--full", with_full, "Also run the reference (warm solves full)");
  return nb::run_app(cli, argc, argv, [&] {
    const PoseGraph graph = read_g2o(run + "/graph.g2o", window - 1).graph;
    const std::vector<nb::Pose> odometry = nb::read_kitti_poses(run + "/odometry.txt");
    const std::vector<nb::Pose> gt = nb::read_kitti_poses(gt_path);
    const auto [local, loops] = split(graph, odometry, loop_frames(run + "/loops.txt"));
    // nb_infer's defaults: Huber on the loops, rejection, auto start.
    OptimiserOptions options;
    options.robust = RobustKernel::huber;
    options.reject_outlier_loops = true;
    options.threads = nb::app_threads();

    std::vector<Row> rows;
    rows.push_back({"online, warm solves light", nb::optimise_online(local, loops, options, nb::WarmSolve::light)});
    if (with_full)
      rows.push_back({"online, warm solves full", nb::optimise_online(local, loops, options, nb::WarmSolve::full)});
    nb::AcceptedLoop all{static_cast<int>(odometry.size()) - 1, {}};
    for (const auto& l : loops) all.edges.insert(all.edges.end(), l.edges.begin(), l.edges.end());
    rows.push_back({"batch", nb::optimise_online(local, {all}, options)});

    const double odometry_ate = nb::evaluate_odometry(gt, odometry).ate_m;
    std::printf("%zu nodes, %zu edges, %zu loops; odometry ATE %.2f m\n", graph.nodes.size(), graph.edges.size(),
                loops.size(), odometry_ate);
    std::printf("%-26s %6s %5s %9s %8s %8s %10s %9s %8s\n", "back-end", "solves", "warm", "total(s)", "max(s)", "iters",
                "loops_off", "ATE(m)", "7dof(m)");
    std::vector<nb::PlotSeries> series;
    for (const Row& r : rows) {
      double total = 0, worst = 0;
      int warm = 0, iterations = 0;
      nb::PlotSeries s{r.name, {}, {}};
      for (const nb::OnlineSolve& solve : r.result.solves) {
        total += solve.time_s, worst = std::max(worst, solve.time_s);
        warm += solve.warm, iterations += solve.iterations;
        s.x.push_back(solve.frame), s.y.push_back(solve.time_s);
      }
      const std::vector<nb::Pose> est = poses_in_id_order(r.result.graph);
      nb::MetricOptions seven;
      seven.align = nb::Alignment::seven_dof;
      std::printf("%-26s %6zu %5d %9.2f %8.3f %8d %10zu %9.2f %8.2f\n", r.name.c_str(), r.result.solves.size(), warm,
                  total, worst, iterations, r.result.last.rejected_loops.size(), nb::evaluate_odometry(gt, est).ate_m,
                  nb::evaluate_odometry(gt, est, seven).ate_m);
      if (r.name != "batch") series.push_back(std::move(s));
    }
    if (!plot.empty()) nb::plot_points(plot, series, "frame", "solve time (s)", "online back-end: time of each solve");
    return 0;
  });
}
