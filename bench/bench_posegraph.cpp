// Pose-graph benchmark: the g2o datasets in ../shared/data/posegraph from each start against their
// published optima, and KITTI-00-sized windowed graphs (N = 3) with true and false loops: time,
// iterations, chi2, ATE, loops rejected. --baseline adds the obvious autodiff-quaternion Ceres set-up
// for a same-machine comparison.
#include <ceres/autodiff_cost_function.h>
#include <ceres/ceres.h>
#include <Eigen/Cholesky>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <string>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "nb/app/app.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "support/windowed_graph_sim.h"

namespace {
using namespace nb::posegraph;
using nb::test::make_windowed_graph;
using nb::test::WindowedGraph;
using nb::test::WindowedGraphOptions;

struct Row {
  std::string name, robust;
  double published;                     // <= 0: none
  std::function<WindowedGraph()> load;  // g2o datasets: the graph alone (no loop labels)
  OptimiserOptions options;
  std::vector<nb::Pose> gt;  // for ATE, empty for the g2o datasets
  bool baseline = false;     // run the autodiff quaternion baseline instead of optimise()
};

// sphere2500 with every measured rotation perturbed by sigma (rad, per axis) and its start re-chained
// from the perturbed odometry: a higher-noise sphere (no published optimum).
PoseGraph noisy_sphere(PoseGraph g, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  for (Edge& e : g.edges) {
    const Eigen::Vector3d w(n(rng), n(rng), n(rng));
    e.T_from_to.linear() = e.T_from_to.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  }
  for (const Edge& e : g.edges)
    if (e.to == e.from + 1) g.nodes[e.to] = g.nodes[e.from] * e.T_from_to;
  return g;
}

double ate(const std::vector<nb::Pose>& gt, const std::vector<nb::Pose>& est) {
  return nb::evaluate_odometry(gt, est, nb::MetricOptions{}).ate_m;
}

// Baseline: the obvious Ceres set-up (as Ceres' pose_graph_3d example does it, written here from its
// description): position and quaternion blocks, autodiff residual [R_a^T (p_b - p_a) - p_ab;
// 2 vec(q_ab^-1 q_a^-1 q_b)] whitened by the information's Cholesky factor, quaternion manifold.
struct BaselineCost {
  Eigen::Vector3d p_ab;
  Eigen::Quaterniond q_ab;
  Eigen::Matrix<double, 6, 6> sqrt_info;
  template <typename T>
  bool operator()(const T* pa, const T* qa, const T* pb, const T* qb, T* out) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_a(pa), p_b(pb);
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(qa), q_b(qb);
    const Eigen::Quaternion<T> q_ab_est = q_a.conjugate() * q_b;
    const Eigen::Matrix<T, 3, 1> p_ab_est = q_a.conjugate() * (p_b - p_a);
    const Eigen::Quaternion<T> dq = q_ab.template cast<T>() * q_ab_est.conjugate();
    Eigen::Matrix<T, 6, 1> r;
    r.template head<3>() = p_ab_est - p_ab.template cast<T>();
    r.template tail<3>() = T(2.0) * dq.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> whitened(out);
    whitened = sqrt_info.template cast<T>() * r;
    return true;
  }
};

OptimiserReport baseline(PoseGraph& g, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  std::map<int, std::array<double, 3>> p;
  std::map<int, std::array<double, 4>> q;
  for (const auto& [id, T] : g.nodes) {
    const Eigen::Quaterniond r(T.linear());
    p[id] = {T.translation().x(), T.translation().y(), T.translation().z()};
    q[id] = {r.x(), r.y(), r.z(), r.w()};
  }
  ceres::Problem problem;
  ceres::Manifold* quaternion = new ceres::EigenQuaternionManifold;
  for (const Edge& e : g.edges) {
    const nb::Mat6 info = 0.5 * (e.information + e.information.transpose());
    auto* cost = new ceres::AutoDiffCostFunction<BaselineCost, 6, 3, 4, 3, 4>(
        new BaselineCost{e.T_from_to.translation(), Eigen::Quaterniond(e.T_from_to.linear()), info.llt().matrixU()});
    problem.AddResidualBlock(cost, nullptr, p[e.from].data(), q[e.from].data(), p[e.to].data(), q[e.to].data());
    problem.SetManifold(q[e.from].data(), quaternion);
    problem.SetManifold(q[e.to].data(), quaternion);
  }
  const int first = *g.gauge().begin();
  problem.SetParameterBlockConstant(p[first].data());
  problem.SetParameterBlockConstant(q[first].data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = 200;
  options.num_threads = threads;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (auto& [id, T] : g.nodes) {
    T.translation() = Eigen::Vector3d(p[id][0], p[id][1], p[id][2]);
    T.linear() = Eigen::Quaterniond(q[id][3], q[id][0], q[id][1], q[id][2]).normalized().toRotationMatrix();
  }
  OptimiserReport r;
  r.nodes = g.nodes.size();
  r.edges = g.edges.size();
  r.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  r.final_chi2 = graph_chi2(g);  // this project's error at the baseline's solution
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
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
  bool with_baseline = false;
  cli.add_flag("--baseline", with_baseline,
               "Also time the autodiff quaternion set-up on parking-garage and sphere2500");
  WindowedGraphOptions sim;
  cli.add_option("--drift-yaw", sim.drift_yaw, "Simulated odometry yaw bias (rad per frame)");
  cli.add_option("--drift-scale", sim.drift_scale, "Simulated odometry scale bias per frame");
  cli.add_option("--odom-rot-noise", sim.odom_rot_noise, "Simulated odometry rotation noise per frame (rad)");
  double sphere_rot_noise = 0.2;
  cli.add_option("--sphere-rot-noise", sphere_rot_noise, "Rotation noise added to sphere2500's measurements (rad)");
  cli.add_option("--dump-kitti", dump, "Also write the KITTI-00 windowed graph with 5 false loops as g2o");
  return nb::run_app(cli, argc, argv, [&] {
    const std::string pg = data + "/posegraph/";
    std::vector<Row> rows;
    auto g2o_row = [&](const std::string& name, std::function<PoseGraph()> load, Initialisation init, double published,
                       bool base = false) {
      Row r;
      r.name = name;
      r.robust = base ? "baseline" : "none";
      r.baseline = base;
      r.published = published;
      r.load = [load] { return WindowedGraph{load(), {}, {}, {}}; };
      r.options.init = init;
      rows.push_back(r);
    };
    auto file = [&](const std::string& name) { return [path = pg + name + ".g2o"] { return read_g2o(path).graph; }; };
    // Every g2o graph from each start; auto is the default.
    auto g2o = [&](const std::string& name, std::function<PoseGraph()> load, double published) {
      for (Initialisation init : {Initialisation::odometry, Initialisation::chordal, Initialisation::automatic})
        g2o_row(name, load, init, published);
    };
    if (with_baseline) {
      g2o_row("parking-garage", file("parking-garage"), Initialisation::odometry, 1.2684, true);
      g2o_row("sphere2500", file("sphere2500"), Initialisation::odometry, 1.3515e3, true);
    }
    g2o("tinyGrid3D", file("tinyGrid3D"), 0);
    g2o("smallGrid3D", file("smallGrid3D"), 0);
    g2o("parking-garage", file("parking-garage"), 1.2684);
    g2o("sphere2500", file("sphere2500"), 1.3515e3);
    char noisy[64];
    std::snprintf(noisy, sizeof noisy, "sphere2500-rot%g", sphere_rot_noise);
    g2o(
        noisy, [load = file("sphere2500"), sigma = sphere_rot_noise] { return noisy_sphere(load(), sigma, 1); }, 0);
    g2o("torus3D", file("torus3D"), 2.4235e4);
    g2o("cubicle", file("cubicle"), 2.75e3);

    const std::vector<nb::Pose> gt = nb::read_kitti_poses(data + "/kitti/poses/00.txt");
    if (!dump.empty()) {
      WindowedGraphOptions w = sim;
      w.false_loops = 5;
      write_g2o(dump, make_windowed_graph(gt, w).graph);
    }
    auto kitti = [&](int false_loops, Initialisation init, RobustKernel robust, bool reject) {
      Row r;
      r.name = "kitti00-N3" + (false_loops ? "+" + std::to_string(false_loops) + "false" : std::string());
      r.robust = robust_kernel_name(robust) + (reject ? "+reject" : "");
      r.published = 0;
      WindowedGraphOptions w = sim;
      w.false_loops = false_loops;
      r.load = [gt, w] { return make_windowed_graph(gt, w); };
      r.options.init = init;
      r.options.robust = robust;
      r.options.reject_outlier_loops = reject;
      r.gt = gt;
      rows.push_back(r);
    };
    for (Initialisation init : {Initialisation::odometry, Initialisation::automatic}) {
      kitti(0, init, RobustKernel::none, false);
      kitti(0, init, RobustKernel::huber, true);
      kitti(5, init, RobustKernel::none, false);
      kitti(5, init, RobustKernel::huber, false);
      kitti(5, init, RobustKernel::cauchy, false);
      kitti(5, init, RobustKernel::huber, true);
      kitti(5, init, RobustKernel::cauchy, true);
    }

    std::printf(
        "threads %d, median of %d runs; CPU = process CPU time of the optimisation (all threads); init: "
        "asked -> used; rejected: false loops / true loops switched off\n\n",
        nb::app_threads(), repeats);
    std::printf(
        "| graph | init | robust | nodes | edges | iters | wall (s) | CPU (s) | final chi2 | published | diff |"
        " ATE start -> end (m) | rejected |\n");
    std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n");
    for (Row& r : rows) {
      if (!only.empty() && r.name.find(only) == std::string::npos) continue;
      r.options.threads = nb::app_threads();
      std::vector<double> times, cpu;
      OptimiserReport rep;
      WindowedGraph wg;
      double ate0 = 0, ate1 = 0;
      for (int k = 0; k < repeats; ++k) {
        wg = r.load();
        PoseGraph& g = wg.graph;
        if (!r.gt.empty()) ate0 = ate(r.gt, poses_in_id_order(g));
        const std::clock_t c0 = std::clock();
        rep = r.baseline ? baseline(g, r.options.threads) : optimise(g, r.options);
        cpu.push_back(double(std::clock() - c0) / CLOCKS_PER_SEC);
        times.push_back(rep.time_s);
        if (!r.gt.empty()) ate1 = ate(r.gt, poses_in_id_order(g));
      }
      std::sort(times.begin(), times.end());
      std::sort(cpu.begin(), cpu.end());
      char pub[32] = "-", diff[32] = "-", ate_s[48] = "-", rejected[48] = "-";
      if (r.published > 0) {
        std::snprintf(pub, sizeof pub, "%.5g", r.published);
        std::snprintf(diff, sizeof diff, "%+.2f%%", 100.0 * (rep.final_chi2 / r.published - 1.0));
      }
      if (!r.gt.empty()) {
        std::snprintf(ate_s, sizeof ate_s, "%.2f -> %.2f", ate0, ate1);
        size_t false_off = 0;
        for (const RejectedLoop& l : rep.rejected_loops)
          false_off += std::count(wg.false_loops.begin(), wg.false_loops.end(), l.edge);
        std::snprintf(rejected, sizeof rejected, "%zu / %zu", false_off, rep.rejected_loops.size() - false_off);
      }
      const std::string init =
          r.baseline ? "odometry" : initialisation_name(r.options.init) + " -> " + initialisation_name(rep.init);
      std::printf("| %s | %s | %s | %zu | %zu | %d | %.3f | %.3f | %.6g | %s | %s | %s | %s |\n", r.name.c_str(),
                  init.c_str(), r.robust.c_str(), rep.nodes, rep.edges, rep.iterations, times[times.size() / 2],
                  cpu[cpu.size() / 2], rep.final_chi2, pub, diff, ate_s, rejected);
      std::fflush(stdout);
    }
    return 0;
  });
}
