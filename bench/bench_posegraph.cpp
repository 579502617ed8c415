// links: nb_posegraph
// Pose-graph benchmark: the g2o datasets in ../shared/data/posegraph against their published optima,
// and KITTI-00-sized windowed graphs (N = 3) with true and false loops: time, iterations, chi2, ATE.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimizer.h"
#include "backend/pose_graph/windowed_graph.h"
#include "nb/app/app.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"

namespace {
using namespace nb::posegraph;

struct Row {
  std::string name, init, robust;
  double published;  // <= 0: none
  std::function<PoseGraph()> load;
  OptimizerOptions options;
  std::vector<nb::Pose> gt;  // for ATE, empty for the g2o datasets
};

double ate(const std::vector<nb::Pose>& gt, const std::vector<nb::Pose>& est) {
  return nb::evaluate_odometry(gt, est, nb::MetricOptions{}).ate_m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Pose-graph optimisation benchmark", "bench_posegraph"};
  std::string data = std::string(NB_SOURCE_DIR) + "/../shared/data";
  int repeats = 3;
  std::string only;
  cli.add_option("--data", data, "Shared data folder");
  cli.add_option("--repeats", repeats, "Runs per row (median time)")->check(CLI::PositiveNumber);
  cli.add_option("--only", only, "Run only rows whose name contains this");
  std::string dump;
  nb::posegraph::WindowedGraphOptions sim;
  cli.add_option("--drift-yaw", sim.drift_yaw, "Simulated odometry yaw bias (rad per frame)");
  cli.add_option("--drift-scale", sim.drift_scale, "Simulated odometry scale bias per frame");
  cli.add_option("--odom-rot-noise", sim.odom_rot_noise, "Simulated odometry rotation noise per frame (rad)");
  cli.add_option("--dump-kitti", dump, "Also write the KITTI-00 windowed graph with 5 false loops as g2o");
  return nb::run_app(cli, argc, argv, [&] {
    const std::string pg = data + "/posegraph/";
    std::vector<Row> rows;
    auto g2o = [&](const std::string& name, Initialisation init, double published) {
      Row r;
      r.name = name;
      r.init = init == Initialisation::chordal ? "chordal" : "odometry";
      r.robust = "none";
      r.published = published;
      r.load = [path = pg + name + ".g2o"] { return read_g2o(path).graph; };
      r.options.init = init;
      rows.push_back(r);
    };
    g2o("smallGrid3D", Initialisation::odometry, 0);
    g2o("parking-garage", Initialisation::odometry, 1.2684);
    g2o("sphere2500", Initialisation::odometry, 1.3515e3);
    g2o("sphere2500", Initialisation::chordal, 1.3515e3);
    g2o("torus3D", Initialisation::odometry, 2.4235e4);
    g2o("torus3D", Initialisation::chordal, 2.4235e4);
    g2o("cubicle", Initialisation::odometry, 2.75e3);
    g2o("cubicle", Initialisation::chordal, 2.75e3);

    const std::vector<nb::Pose> gt = nb::read_kitti_poses(data + "/kitti/poses/00.txt");
    if (!dump.empty()) {
      WindowedGraphOptions w = sim;
      w.false_loops = 5;
      write_g2o(dump, make_windowed_graph(gt, w).graph);
    }
    auto kitti = [&](const std::string& label, int false_loops, RobustKernel robust, bool reject) {
      Row r;
      r.name = "kitti00-N3" + label;
      r.init = "odometry";
      r.robust = robust_kernel_name(robust) + (reject ? "+reject" : "");
      r.published = 0;
      WindowedGraphOptions w = sim;
      w.false_loops = false_loops;
      r.load = [gt, w] { return make_windowed_graph(gt, w).graph; };
      r.options.robust = robust;
      r.options.reject_outlier_loops = reject;
      r.gt = gt;
      rows.push_back(r);
    };
    kitti("", 0, RobustKernel::none, false);
    kitti("+5false", 5, RobustKernel::none, false);
    kitti("+5false", 5, RobustKernel::huber, false);
    kitti("+5false", 5, RobustKernel::cauchy, false);
    kitti("+5false", 5, RobustKernel::cauchy, true);

    std::printf("threads %d, median of %d runs\n\n", nb::app_threads(), repeats);
    std::printf("| graph | init | robust | nodes | edges | iters | time (s) | final chi2 | published | diff | ATE start -> end (m) |\n");
    std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for (Row& r : rows) {
      if (!only.empty() && r.name.find(only) == std::string::npos) continue;
      r.options.threads = nb::app_threads();
      std::vector<double> times;
      OptimizerReport rep;
      double ate0 = 0, ate1 = 0;
      for (int k = 0; k < repeats; ++k) {
        PoseGraph g = r.load();
        if (!r.gt.empty()) ate0 = ate(r.gt, poses_in_id_order(g));
        rep = optimize(g, r.options);
        times.push_back(rep.time_s);
        if (!r.gt.empty()) ate1 = ate(r.gt, poses_in_id_order(g));
      }
      std::sort(times.begin(), times.end());
      char pub[32] = "-", diff[32] = "-", ate_s[48] = "-";
      if (r.published > 0) {
        std::snprintf(pub, sizeof pub, "%.5g", r.published);
        std::snprintf(diff, sizeof diff, "%+.2f%%", 100.0 * (rep.final_chi2 / r.published - 1.0));
      }
      if (!r.gt.empty()) std::snprintf(ate_s, sizeof ate_s, "%.2f -> %.2f", ate0, ate1);
      std::printf("| %s | %s | %s | %zu | %zu | %d | %.3f | %.6g | %s | %s | %s |\n", r.name.c_str(), r.init.c_str(),
                  r.robust.c_str(), rep.nodes, rep.edges, rep.iterations, times[times.size() / 2], rep.final_chi2, pub,
                  diff, ate_s);
      std::fflush(stdout);
    }
    return 0;
  });
}
