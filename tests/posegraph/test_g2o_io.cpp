// g2o reading and writing: the shared benchmark files, round trips, FIX, skipped tags, errors.
#include <gtest/gtest.h>

#include <fstream>

#include "backend/pose_graph/g2o_io.h"
#include "nb/base/error.h"
#include "support/test_data.h"

namespace {
using namespace nb::posegraph;

std::string write_text(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const char* kVertices =
    "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
    "VERTEX_SE3:QUAT 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476\n"
    "VERTEX_SE3:QUAT 2 1 1 0 0 0 0 1\n";
const char* kInfo = " 1 0 0 0 0 0 2 0 0 0 0 3 0 0 0 4 0 0 5 0 6";

TEST(G2oIo, ReadsTheTinyGridBenchmark) {
  NB_REQUIRE_SHARED_DATA();
  const G2oReadResult r = read_g2o(nb::test::shared_data("posegraph/tinyGrid3D.g2o"));
  EXPECT_EQ(r.graph.nodes.size(), 9u);
  EXPECT_EQ(r.graph.edges.size(), 11u);
  EXPECT_EQ(r.skipped_total(), 0);
  EXPECT_TRUE(r.graph.nodes.at(0).isApprox(nb::Pose::Identity()));
  const Edge& e = r.graph.edges[0];
  EXPECT_EQ(e.kind, std::abs(e.from - e.to) > 1 ? EdgeKind::loop : EdgeKind::local);
  EXPECT_TRUE(e.information.isApprox(e.information.transpose()));
}

TEST(G2oIo, InformationUpperTriangleInG2oOrder) {
  const std::string dir = nb::test::temp_dir("g2o_info");
  const std::string path = write_text(dir, "g.g2o",
                                      std::string(kVertices) + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1" +
                                          " 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21\n");
  const Edge e = read_g2o(path).graph.edges.at(0);
  EXPECT_EQ(e.information(0, 0), 1);
  EXPECT_EQ(e.information(0, 5), 6);
  EXPECT_EQ(e.information(5, 0), 6);
  EXPECT_EQ(e.information(1, 1), 7);
  EXPECT_EQ(e.information(1, 2), 8);
  EXPECT_EQ(e.information(5, 5), 21);
}

TEST(G2oIo, RoundTripKeepsPosesEdgesAndFix) {
  const std::string dir = nb::test::temp_dir("g2o_roundtrip");
  const std::string in = write_text(dir, "in.g2o",
                                    std::string(kVertices) + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.1 0.995" + kInfo +
                                        "\nEDGE_SE3:QUAT 0 2 1 1 0 0 0 0 1" + kInfo + "\nFIX 1\n");
  const G2oReadResult a = read_g2o(in);
  EXPECT_EQ(a.graph.fixed, std::set<int>{1});
  EXPECT_EQ(a.graph.edges[1].kind, EdgeKind::loop);  // |0 - 2| > 1
  write_g2o(dir + "/out.g2o", a.graph);
  const G2oReadResult b = read_g2o(dir + "/out.g2o");
  ASSERT_EQ(b.graph.nodes.size(), a.graph.nodes.size());
  ASSERT_EQ(b.graph.edges.size(), a.graph.edges.size());
  EXPECT_EQ(b.graph.fixed, a.graph.fixed);
  for (const auto& [id, T] : a.graph.nodes) EXPECT_LT((b.graph.nodes.at(id).matrix() - T.matrix()).norm(), 1e-15);
  for (size_t k = 0; k < a.graph.edges.size(); ++k) {
    EXPECT_LT((b.graph.edges[k].T_from_to.matrix() - a.graph.edges[k].T_from_to.matrix()).norm(), 1e-15);
    EXPECT_EQ(b.graph.edges[k].information, a.graph.edges[k].information);
  }
}

TEST(G2oIo, LocalWindowOverridesTheLoopRule) {
  const std::string dir = nb::test::temp_dir("g2o_window");
  const std::string in =
      write_text(dir, "in.g2o", std::string(kVertices) + "EDGE_SE3:QUAT 0 2 1 1 0 0 0 0 1" + kInfo + "\n");
  EXPECT_EQ(read_g2o(in, 1).graph.edges[0].kind, EdgeKind::loop);
  EXPECT_EQ(read_g2o(in, 2).graph.edges[0].kind, EdgeKind::local);
}

TEST(G2oIo, OtherTagsAreSkippedAndCounted) {
  const std::string dir = nb::test::temp_dir("g2o_skip");
  const std::string in =
      write_text(dir, "in.g2o",
                 std::string(kVertices) + "VERTEX_SE2 7 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nVERTEX_SE2 8 0 0 0\n");
  const G2oReadResult r = read_g2o(in);
  EXPECT_EQ(r.skipped.at("VERTEX_SE2"), 2);
  EXPECT_EQ(r.skipped.at("EDGE_SE2"), 1);
  EXPECT_EQ(r.skipped_total(), 3);
  EXPECT_EQ(r.graph.nodes.size(), 3u);
}

void expect_error(const std::string& path, const std::string& fragment) {
  try {
    read_g2o(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(G2oIo, MalformedLinesNameFileAndLine) {
  const std::string dir = nb::test::temp_dir("g2o_bad");
  expect_error(write_text(dir, "short.g2o", std::string(kVertices) + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 2\n"),
               "short.g2o:4: EDGE_SE3:QUAT needs 30 numbers");
  expect_error(write_text(dir, "nan.g2o", "VERTEX_SE3:QUAT 0 0 0 x 0 0 0 1\n"), "nan.g2o:1: not a number: 'x'");
  expect_error(
      write_text(dir, "undeclared.g2o", std::string(kVertices) + "EDGE_SE3:QUAT 0 9 1 0 0 0 0 0 1" + kInfo + "\n"),
      "undeclared.g2o:4:");
  expect_error(write_text(dir, "dup.g2o", std::string(kVertices) + "VERTEX_SE3:QUAT 2 0 0 0 0 0 0 1\n"),
               "dup.g2o:4: duplicate vertex 2");
  expect_error(write_text(dir, "zeroq.g2o", "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n"),
               "zeroq.g2o:1: vertex 0: quaternion has zero norm");
  expect_error(write_text(dir, "fix.g2o", std::string(kVertices) + "FIX 5\n"),
               "fix.g2o:4: FIX names undeclared vertex 5");
  expect_error(write_text(dir, "empty.g2o", "# nothing\n"), "no VERTEX_SE3:QUAT");
  expect_error(write_text(dir, "half.g2o", "VERTEX_SE3:QUAT 1.5 0 0 0 0 0 0 1\n"),
               "half.g2o:1: vertex id must be an integer");
  expect_error(write_text(dir, "huge.g2o", "VERTEX_SE3:QUAT 1099511627776 0 0 0 0 0 0 1\n"),
               "huge.g2o:1: vertex id 1099511627776.000000 is out of range");
}

}  // namespace
