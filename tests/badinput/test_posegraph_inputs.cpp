// nb_posegraph on bad input: non-finite or absurd numbers refused on read with file:line, graphs with
// nothing to optimise, configs with bad values, outputs onto inputs or into unwritable places.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "backend/pose_graph/g2o_io.h"
#include "badinput/fixtures.h"
#include "support/test_data.h"

namespace nb::test {
namespace {
namespace fs = std::filesystem;

// small_g2o() with line `line` (1-based) replaced by `bad` ("" keeps the file), in a fresh folder.
struct GraphCase {
  std::string dir, g2o;
  GraphCase(const std::string& name, int line = 0, const std::string& bad = "") : dir(temp_dir("badinput_" + name)) {
    g2o = dir + "/in.g2o";
    std::istringstream in(small_g2o());
    std::string text;
    int n = 0;
    for (std::string l; std::getline(in, l);) text += (++n == line ? bad : l) + "\n";
    write_text(g2o, text);
  }
  CommandResult run(const std::string& args = "") const {
    return run_command(app("backend/nb_posegraph") + " --threads 1 --input " + g2o + " " + args);
  }
};

const std::string kInfo = " 100 0 0 0 0 0 100 0 0 0 0 100 0 0 0 100 0 0 100 0 100";

TEST(BadInputPosegraph, NonFiniteNumbersAreRefusedOnRead) {
  EXPECT_TRUE(
      exits_with(GraphCase("pg_nan_info", 5, "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071 0.7071 nan" + kInfo.substr(4)).run(),
                 1, "in.g2o:5: not a finite number: 'nan'"));
  EXPECT_TRUE(exits_with(GraphCase("pg_inf_meas", 6, "EDGE_SE3:QUAT 1 2 inf 0 0 0 0 0.7071 0.7071" + kInfo).run(), 1,
                         "in.g2o:6: not a finite number: 'inf'"));
  EXPECT_TRUE(exits_with(GraphCase("pg_nan_vertex", 2, "VERTEX_SE3:QUAT 1 NaN 0 0 0 0 0.7071 0.7071").run(), 1,
                         "in.g2o:2: not a finite number: 'NaN'"));
  EXPECT_TRUE(exits_with(GraphCase("pg_huge_vertex", 3, "VERTEX_SE3:QUAT 2 1e300 0 0 0 0 1 0").run(), 1,
                         "in.g2o:3: vertex 2: translation 1e+300 m is beyond"));
  EXPECT_TRUE(exits_with(GraphCase("pg_huge_quat", 3, "VERTEX_SE3:QUAT 2 1 0.9 0 0 0 1e300 0").run(), 1,
                         "in.g2o:3: vertex 2: quaternion norm"));
}

TEST(BadInputPosegraph, AbsurdOrIndefiniteInformationIsRefusedNamingTheLine) {
  EXPECT_TRUE(exits_with(
      GraphCase("pg_huge_info", 7, "EDGE_SE3:QUAT 2 3 1 0 0 0 0 0.7071 0.7071 1e300" + kInfo.substr(4)).run(), 1,
      "in.g2o:7: edge 2 -> 3: information entry (x, x) = 1e+300 is beyond 1e12"));
  EXPECT_TRUE(
      exits_with(GraphCase("pg_neg_info", 8,
                           "EDGE_SE3:QUAT 3 0 1 0 0 0 0 0.7071 0.7071" + kInfo.substr(0, kInfo.size() - 4) + " -5")
                     .run(),
                 1, "in.g2o:8: edge 3 -> 0: information diagonal (qz) = -5.000000 must be positive"));
  std::string zeros;
  for (int k = 0; k < 21; ++k) zeros += " 0";
  EXPECT_TRUE(exits_with(GraphCase("pg_zero_info", 5, "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071 0.7071" + zeros).run(), 1,
                         "in.g2o:5: edge 0 -> 1: information diagonal (x) = 0.000000 must be positive"));
}

TEST(BadInputPosegraph, NothingToOptimiseWritesTheInputUnchanged) {
  // No edges, one vertex, every vertex fixed.
  const std::string no_edges = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
  const std::string one_vertex = "VERTEX_SE3:QUAT 5 1 2 3 0 0 0 1\n";
  const std::string all_fixed = small_g2o() + "FIX 1 2 3\n";
  int k = 0;
  for (const std::string& text : {no_edges, one_vertex, all_fixed}) {
    const std::string dir = temp_dir("badinput_pg_nothing" + std::to_string(k++));
    write_text(dir + "/in.g2o", text);
    const CommandResult r = run_command(app("backend/nb_posegraph") + " --input " + dir + "/in.g2o --output " + dir +
                                        "/out.g2o --json " + dir + "/r.json");
    EXPECT_TRUE(exits_with(r, 0, "nothing to optimise")) << text;
    EXPECT_EQ(r.output.find("-2 iterations"), std::string::npos) << r.output;
    const posegraph::PoseGraph in = posegraph::read_g2o(dir + "/in.g2o").graph,
                               out = posegraph::read_g2o(dir + "/out.g2o").graph;
    ASSERT_EQ(in.nodes.size(), out.nodes.size());
    for (const auto& [id, T] : in.nodes) EXPECT_TRUE(T.isApprox(out.nodes.at(id), 1e-12)) << id;
    const auto json = nlohmann::json::parse(read_text(dir + "/r.json"));
    EXPECT_EQ(json.at("iterations"), 0) << json;
    EXPECT_EQ(json.at("termination"), "nothing_to_optimise") << json;
    EXPECT_EQ(json.at("final_chi2"), json.at("initial_chi2")) << json;
  }
}

TEST(BadInputPosegraph, OutputsNeverOverwriteTheInputOrEachOther) {
  const GraphCase c("pg_same");
  const std::string before = read_text(c.g2o);
  EXPECT_TRUE(exits_with(c.run("--output " + c.g2o), 1, "--output " + c.g2o + " is also the input --input"));
  EXPECT_EQ(read_text(c.g2o), before);
  EXPECT_TRUE(
      exits_with(c.run("--output " + c.dir + "/o.g2o --json " + c.dir + "/o.g2o"), 1, "--output and --json both name"));
  EXPECT_TRUE(exits_with(c.run("--kitti " + c.dir + "/../" + fs::path(c.dir).filename().string() + "/in.g2o"), 1,
                         "is also the input --input"));
}

TEST(BadInputPosegraph, FoldersAndUnwritablePlacesAreNamed) {
  const GraphCase c("pg_places");
  EXPECT_TRUE(exits_with(run_command(app("backend/nb_posegraph") + " --input " + c.dir), 1,
                         c.dir + ": is a folder, expected a file"));
  EXPECT_TRUE(exits_with(c.run("--config " + c.dir), 1, c.dir + ": is a folder"));
  EXPECT_TRUE(exits_with(c.run("--output " + c.g2o + "/out/o.g2o"), 1,
                         "cannot create the folder " + c.g2o + "/out: " + c.g2o + " is not a folder"));
}

TEST(BadInputPosegraph, ConfigValuesAreValidated) {
  const GraphCase c("pg_config");
  const auto with_config = [&](const std::string& yaml) {
    write_text(c.dir + "/c.yaml", yaml);
    return c.run("--config " + c.dir + "/c.yaml");
  };
  EXPECT_TRUE(
      exits_with(with_config("function_tolerance: .nan\n"), 1, "c.yaml:1: 'function_tolerance' must be finite"));
  EXPECT_TRUE(exits_with(with_config("robust_scale: -1\n"), 1, "'robust_scale' = -1"));
  EXPECT_TRUE(
      exits_with(with_config("max_iterations: 5\nmax_iterations: 6\n"), 1, "c.yaml:2: duplicate key 'max_iterations'"));
  EXPECT_TRUE(exits_with(with_config(""), 0, "chi2"));  // an empty config: every default
}

}  // namespace
}  // namespace nb::test
