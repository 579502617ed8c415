// Seeded fuzzing of the readers of g2o graphs, KITTI trajectories, calib.txt and YAML configs: byte
// flips, numbers replaced by nan/inf/1e300, truncation, duplicated and dropped lines. Every mutation
// must either raise nb::Error or give a result that is finite, and so must what is computed from it (the
// graph's chi2 and optimisation, the trajectory's metrics, the calibration's baseline). A crash ends the
// test binary; the input that caused it is the file named last in the test's folder.
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <random>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/optimiser_config.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "badinput/fixtures.h"
#include "nb/config/config_reader.h"
#include "nb/data/kitti_calib.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"

namespace nb::test {
namespace {

constexpr int kMutations = 300;  // per format

// One random edit of `text`.
std::string mutate(std::string text, std::mt19937& rng) {
  const auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  if (text.empty()) return text;
  switch (pick(5)) {
    case 0:  // a byte set to any value
      text[pick(text.size())] = static_cast<char>(pick(256));
      break;
    case 1: {  // a number replaced by a non-finite or absurd one
      std::vector<std::pair<size_t, size_t>> numbers;
      for (size_t i = 0; i < text.size();) {
        if (std::isdigit(static_cast<unsigned char>(text[i]))) {
          size_t j = i;
          while (j < text.size() && (std::isdigit(static_cast<unsigned char>(text[j])) || std::strchr(".eE+-", text[j]))) ++j;
          numbers.emplace_back(i, j - i);
          i = j;
        } else {
          ++i;
        }
      }
      if (numbers.empty()) break;
      static const char* const kValues[] = {"nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "0", "-0", "1e12", "-1"};
      const auto [at, length] = numbers[pick(numbers.size())];
      text.replace(at, length, kValues[pick(std::size(kValues))]);
      break;
    }
    case 2:  // truncated
      text.resize(pick(text.size()));
      break;
    default: {  // a line duplicated (3) or dropped (4)
      std::vector<size_t> starts{0};
      for (size_t i = 0; i + 1 < text.size(); ++i)
        if (text[i] == '\n') starts.push_back(i + 1);
      const size_t k = pick(starts.size()), begin = starts[k];
      const size_t end = k + 1 < starts.size() ? starts[k + 1] : text.size();
      const std::string line = text.substr(begin, end - begin);
      if (pick(2)) text.insert(end, line.back() == '\n' ? line : "\n" + line);
      else text.erase(begin, end - begin);
    }
  }
  return text;
}

// Feeds kMutations mutations of `valid` (1-3 edits each) to `parse`, which checks what it read. Only
// nb::Error may escape it; returns how many inputs were accepted.
int fuzz(const std::string& name, const std::string& valid, const std::function<void(const std::string&)>& parse) {
  const std::string path = temp_dir("badinput_fuzz_" + name) + "/input";
  write_text(path, valid);
  parse(path);  // the unmutated input is accepted
  std::mt19937 rng(2024);
  int accepted = 0;
  for (int i = 0; i < kMutations; ++i) {
    std::string text = valid;
    for (int e = std::uniform_int_distribution<int>(1, 3)(rng); e > 0; --e) text = mutate(text, rng);
    write_text(path, text);
    try {
      parse(path);
      ++accepted;
    } catch (const Error&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << typeid(e).name() << ": " << e.what();
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << name << " mutation " << i << " failed on this input:\n" << text;
      break;
    }
  }
  std::cout << name << ": " << accepted << " of " << kMutations << " mutations accepted\n";
  return accepted;
}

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

}  // namespace
}  // namespace nb::test
