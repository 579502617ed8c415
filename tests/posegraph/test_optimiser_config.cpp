// configs/posegraph.yaml is the documented default of OptimiserOptions; every key reaches its field, and
// bad names, types, ranges and unknown keys are errors that name the key.
#include <gtest/gtest.h>

#include "backend/pose_graph/optimiser_config.h"
#include "nb/base/error.h"
#include "nb/config/config_reader.h"
#include "support/error_message.h"

namespace {
using namespace nb::posegraph;

std::string config_path() {
  const std::string here = __FILE__;
  return here.substr(0, here.rfind("/tests/")) + "/configs/posegraph.yaml";
}

// Every field that YAML sets, for comparing two OptimiserOptions.
void expect_same(const OptimiserOptions& a, const OptimiserOptions& b) {
  EXPECT_EQ(a.init, b.init);
  EXPECT_EQ(a.trust_region, b.trust_region);
  EXPECT_EQ(a.max_iterations, b.max_iterations);
  EXPECT_EQ(a.function_tolerance, b.function_tolerance);
  EXPECT_EQ(a.robust, b.robust);
  EXPECT_EQ(a.robust_scale, b.robust_scale);
  EXPECT_EQ(a.robust_on, b.robust_on);
  EXPECT_EQ(a.anneal, b.anneal);
  EXPECT_EQ(a.anneal_factor, b.anneal_factor);
  EXPECT_EQ(a.anneal_stage_iterations, b.anneal_stage_iterations);
  EXPECT_EQ(a.reject_outlier_loops, b.reject_outlier_loops);
  EXPECT_EQ(a.reject_chi2, b.reject_chi2);
  EXPECT_EQ(a.reject_rounds, b.reject_rounds);
}

TEST(OptimiserConfig, YamlFileIsTheBuiltInDefault) {
  expect_same(read_optimiser_options(config_path()), OptimiserOptions{});
}

TEST(OptimiserConfig, EveryKeyReachesItsField) {
  const YAML::Node root = YAML::Load(
      "init: chordal\ntrust_region: dogleg\nmax_iterations: 7\nfunction_tolerance: 1e-9\nrobust: cauchy\n"
      "robust_scale: 2.5\nrobust_on: all\nanneal: false\nanneal_factor: 2.0\nanneal_stage_iterations: 3\n"
      "reject_outlier_loops: true\nreject_chi2: 16.8\nreject_rounds: 2\n");
  OptimiserOptions want;
  want.init = Initialisation::chordal;
  want.trust_region = TrustRegion::dogleg;
  want.max_iterations = 7;
  want.function_tolerance = 1e-9;
  want.robust = RobustKernel::cauchy;
  want.robust_scale = 2.5;
  want.robust_on = RobustOn::all;
  want.anneal = false;
  want.anneal_factor = 2.0;
  want.anneal_stage_iterations = 3;
  want.reject_outlier_loops = true;
  want.reject_chi2 = 16.8;
  want.reject_rounds = 2;
  expect_same(read_optimiser_options(nb::ConfigReader(root, "all.yaml")), want);
}

TEST(OptimiserConfig, InitialisationNamesRoundTrip) {
  for (const char* name : {"odometry", "chordal", "auto"})
    EXPECT_EQ(initialisation_name(parse_initialisation(name)), name);
  EXPECT_EQ(OptimiserOptions{}.init, Initialisation::automatic);
  EXPECT_THROW(parse_initialisation("spanning-tree"), nb::Error);
}

TEST(OptimiserConfig, BadValuesAndUnknownKeysNameTheKey) {
  auto message = [](const char* key, const char* value) {
    YAML::Node root = nb::load_yaml_file(config_path());
    root[key] = YAML::Load(value);
    return nb::test::error_message([&] { read_optimiser_options(nb::ConfigReader(root, "bad.yaml")); });
  };
  const std::string name = message("robust", "tukey");
  EXPECT_NE(name.find("bad.yaml"), std::string::npos) << name;
  EXPECT_NE(name.find("'robust'"), std::string::npos) << name;
  EXPECT_NE(name.find("tukey"), std::string::npos) << name;
  const std::string range = message("anneal_factor", "0.5");
  EXPECT_NE(range.find("'anneal_factor' = 0.5"), std::string::npos) << range;
  const std::string type = message("max_iterations", "many");
  EXPECT_NE(type.find("'max_iterations' has the wrong type"), std::string::npos) << type;
  const std::string unknown = message("reject_chi", "3");
  EXPECT_NE(unknown.find("unknown key 'reject_chi'"), std::string::npos) << unknown;
}

}  // namespace
