// nb_posegraph end to end on tinyGrid3D: exit codes, the optimised g2o, the KITTI file, the JSON report,
// and --config with flags that override it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"

namespace {

std::string app() { return std::string(NB_BINARY_DIR) + "/backend/nb_posegraph"; }

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(NbPosegraphApp, WritesGraphTrajectoryAndReport) {
  NB_REQUIRE_SHARED_DATA();
  if (!std::filesystem::exists(app())) GTEST_SKIP() << "nb_posegraph not built: " << app();
  const std::string dir = nb::test::temp_dir("app");
  const std::string input = nb::test::shared_data("posegraph/tinyGrid3D.g2o");
  const std::string cmd = app() + " --input " + input + " --output " + dir + "/out.g2o --kitti " + dir +
                          "/out.txt --json " + dir + "/report.json --init chordal --threads 1 > " + dir + "/log.txt";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir + "/log.txt");

  const nb::posegraph::PoseGraph out = nb::posegraph::read_g2o(dir + "/out.g2o").graph;
  EXPECT_EQ(out.nodes.size(), 9u);
  EXPECT_EQ(out.edges.size(), 11u);
  EXPECT_EQ(nb::read_kitti_poses(dir + "/out.txt").size(), 9u);
  const double chi2 = nb::posegraph::graph_chi2(out);

  const auto json = nlohmann::json::parse(slurp(dir + "/report.json"));
  EXPECT_EQ(json.at("nodes"), 9) << json;
  EXPECT_EQ(json.at("edges"), 11) << json;
  EXPECT_EQ(json.at("init"), "chordal") << json;
  EXPECT_EQ(json.at("left_out_at_start"), 0) << json;  // no kernel, no rejection: the plain chordal start
  EXPECT_GE(json.at("initial_chi2").get<double>(), json.at("final_chi2").get<double>()) << json;
  EXPECT_GT(json.at("iterations").get<int>(), 0) << json;
  EXPECT_GE(json.at("time_s").get<double>(), 0) << json;
  EXPECT_EQ(json.at("termination"), "convergence") << json;
  EXPECT_EQ(json.at("rejected_loops"), nlohmann::json::array()) << json;
  EXPECT_NEAR(json.at("final_chi2").get<double>(), chi2, 1e-6 * chi2);  // the written graph has that chi2
}

TEST(NbPosegraphApp, ConfigIsReadAndFlagsOverrideIt) {
  NB_REQUIRE_SHARED_DATA();
  if (!std::filesystem::exists(app())) GTEST_SKIP() << "nb_posegraph not built: " << app();
  const std::string dir = nb::test::temp_dir("app_config");
  std::ofstream(dir + "/one.yaml") << "max_iterations: 1\n";
  std::ofstream(dir + "/bad.yaml") << "max_iterations: 0\n";
  const std::string run = app() + " --input " + nb::test::shared_data("posegraph/tinyGrid3D.g2o") + " --threads 1";
  auto iterations = [&](const std::string& args) {
    const std::string cmd = run + " " + args + " --json " + dir + "/report.json > " + dir + "/log.txt";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(dir + "/log.txt");
    const auto json = nlohmann::json::parse(slurp(dir + "/report.json"), nullptr, false);
    return json.is_object() ? json.value("iterations", -1) : -1;
  };
  const int capped = iterations("--config " + dir + "/one.yaml");
  const int overridden = iterations("--config " + dir + "/one.yaml --max-iters 100");
  EXPECT_LT(capped, overridden);
  EXPECT_EQ(overridden, iterations(""));  // the built-in default is 100 too

  const std::string bad = run + " --config " + dir + "/bad.yaml 2> " + dir + "/err.txt";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_NE(slurp(dir + "/err.txt").find("'max_iterations' = 0"), std::string::npos) << slurp(dir + "/err.txt");
}

TEST(NbPosegraphApp, BadInputFailsWithTheLine) {
  if (!std::filesystem::exists(app())) GTEST_SKIP() << "nb_posegraph not built: " << app();
  const std::string dir = nb::test::temp_dir("app_bad");
  std::ofstream(dir + "/bad.g2o") << "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 0 0\n";
  const std::string cmd = app() + " --input " + dir + "/bad.g2o 2> " + dir + "/err.txt";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  EXPECT_NE(slurp(dir + "/err.txt").find("bad.g2o:2:"), std::string::npos) << slurp(dir + "/err.txt");
}

}  // namespace
