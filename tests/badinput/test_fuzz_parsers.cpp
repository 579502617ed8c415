// Seeded fuzzing (badinput/fuzz.h) of the readers of g2o graphs, KITTI trajectories, calib.txt, YAML configs
// and edge_sigmas.json: every mutation must either raise nb::Error or give a result that is finite, and so
// must what is computed from it (the graph's chi2 and optimisation, the trajectory's metrics, the
// calibration's baseline, the edges' information).
#include <cmath>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/optimiser_config.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "badinput/fixtures.h"
#include "badinput/fuzz.h"
#include "nb/config/config_reader.h"
#include "nb/data/kitti_calib.h"
#include "nb/eval/edge_sigmas.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"

namespace nb::test {
namespace {

bool finite(const Pose& T) { return T.matrix().allFinite(); }

TEST(BadInputFuzz, G2oGraphs) {
  const int accepted = fuzz("g2o", small_g2o(), [](const std::string& path) {
    posegraph::PoseGraph graph = posegraph::read_g2o(path).graph;
    for (const auto& [id, T] : graph.nodes) ASSERT_TRUE(finite(T)) << "vertex " << id;
    for (const posegraph::Edge& e : graph.edges) ASSERT_TRUE(finite(e.T_from_to) && e.information.allFinite());
    ASSERT_TRUE(std::isfinite(posegraph::graph_chi2(graph)));
    posegraph::OptimiserOptions options;
    options.max_iterations = 20;
    const posegraph::OptimiserReport report = posegraph::optimise(graph, options);
    ASSERT_TRUE(std::isfinite(report.final_chi2));
    for (const auto& [id, T] : graph.nodes) ASSERT_TRUE(finite(T)) << "optimised vertex " << id;
  });
  EXPECT_GT(accepted, 0);  // not everything is refused
}

TEST(BadInputFuzz, KittiTrajectories) {
  const std::string gt_path = temp_dir("badinput_fuzz_gt") + "/gt.txt";
  write_text(gt_path, kitti_trajectory(130));
  const std::vector<Pose> gt = read_trajectory(gt_path).poses;
  const int accepted = fuzz("trajectory", kitti_trajectory(120), [&](const std::string& path) {
    const Trajectory est = read_trajectory(path);
    for (const Pose& T : est.poses) ASSERT_TRUE(finite(T));
    if (est.size() == 0) return;
    for (const Alignment align : {Alignment::none, Alignment::seven_dof}) {
      MetricOptions o;
      o.align = align;
      const OdometryMetrics m = evaluate_odometry(gt, est.poses, est.frames, o);
      for (const double v : {m.ate_m, m.rpe_trans_m, m.rpe_rot_deg, m.ape_trans_rmse_m}) ASSERT_TRUE(std::isfinite(v));
      if (!m.segments.empty()) {
        ASSERT_TRUE(std::isfinite(m.t_err_pct) && std::isfinite(m.r_err_deg_per_100m));
      }
    }
  });
  EXPECT_GT(accepted, 0);
}

TEST(BadInputFuzz, KittiCalibrations) {
  const int accepted = fuzz("calib", kKittiCalib, [](const std::string& path) {
    const KittiCalib calib = read_kitti_calib(path, 1241, 376);
    for (const auto& P : calib.P) ASSERT_TRUE(P.allFinite() && P(0, 0) > 0 && P(1, 1) > 0);
    ASSERT_TRUE(std::isfinite(calib.baseline(2, 3)));
  });
  EXPECT_GT(accepted, 0);
}

TEST(BadInputFuzz, YamlConfigs) {
  const std::string yaml =
      "init: odometry\ntrust_region: lm\nmax_iterations: 100\nfunction_tolerance: 1.0e-7\nrobust: huber\n"
      "robust_scale: 3.5\nrobust_on: loops\nanneal: true\nanneal_factor: 4.0\nreject_outlier_loops: false\n"
      "reject_chi2: 22.46\n";
  const int accepted = fuzz("yaml", yaml, [](const std::string& path) {
    YAML::Node root = load_yaml_file(path);
    apply_yaml_override(root, "max_iterations=50");
    const posegraph::OptimiserOptions o = posegraph::read_optimiser_options(ConfigReader(root, path));
    for (const double v : {o.function_tolerance, o.robust_scale, o.anneal_factor, o.reject_chi2})
      ASSERT_TRUE(std::isfinite(v));
  });
  EXPECT_GT(accepted, 0);
}

TEST(BadInputFuzz, EdgeSigmas) {
  const std::string dir = temp_dir("badinput_fuzz_sigmas_valid");
  EdgeSigmas valid;
  valid.local << 0.02, 0.01, 0.05, 0.001, 0.002, 0.001;
  valid.loop << 0.2, 0.1, 0.3, 0.01, 0.02, 0.01;
  valid.local_edges = 4000;
  valid.loop_edges = 120;
  valid.export_id = "20261222-1";
  write_edge_sigmas(dir + "/edge_sigmas.json", valid);
  const int accepted = fuzz("edge_sigmas", read_text(dir + "/edge_sigmas.json"), [](const std::string& path) {
    const EdgeSigmas s = read_edge_sigmas(path);
    for (const Mat6& info : {s.local_information(), s.loop_information()}) {
      ASSERT_TRUE(info.allFinite());
      ASSERT_GT(info.diagonal().minCoeff(), 0.0);  // every axis holds some information
    }
  });
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace nb::test
