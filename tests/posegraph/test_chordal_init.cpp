// Chordal initialisation: exact recovery on noise-free graphs, edges left out, and the robust start
// that leaves out the loops contradicting it.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "backend/pose_graph/chordal_init.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "nb/base/error.h"

namespace {
using nb::Pose;
using nb::Vec6;
using namespace nb::posegraph;

// Random poses with exact relative measurements on a chain plus random extra edges (loops); anisotropic
// information.
PoseGraph exact_graph(int n, std::mt19937& rng, std::vector<Pose>& truth) {
  std::normal_distribution<double> g;
  PoseGraph graph;
  truth.clear();
  for (int k = 0; k < n; ++k) {
    Vec6 xi;
    for (int c = 0; c < 6; ++c) xi[c] = g(rng) * (c < 3 ? 10.0 : 1.2);
    truth.push_back(nb::se3::exp(xi));
  }
  auto add = [&](int i, int j) {
    Edge e;
    e.from = i;
    e.to = j;
    e.T_from_to = nb::se3::between(truth[i], truth[j]);
    e.information.diagonal() << 10, 20, 5, 400, 300, 100;
    graph.edges.push_back(e);
  };
  for (int k = 0; k + 1 < n; ++k) add(k, k + 1);
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int k = 0; k < n; ++k) {
    const int i = pick(rng), j = pick(rng);
    if (i == j) continue;
    add(i, j);
    graph.edges.back().kind = EdgeKind::loop;
  }
  // Start: wrong poses everywhere except the gauge.
  graph.nodes[0] = truth[0];
  for (int k = 1; k < n; ++k) graph.nodes[k] = Pose::Identity();
  return graph;
}

TEST(ChordalInit, RecoversNoiseFreeGraphsExactly) {
  std::mt19937 rng(11);
  std::vector<Pose> truth;
  PoseGraph g = exact_graph(60, rng, truth);
  chordal_initialisation(g);
  for (int k = 0; k < 60; ++k) {
    EXPECT_LT((g.nodes.at(k).linear() - truth[k].linear()).norm(), 1e-9) << k;
    EXPECT_LT((g.nodes.at(k).translation() - truth[k].translation()).norm(), 1e-8) << k;
  }
  EXPECT_LT(graph_chi2(g), 1e-12);
}

TEST(ChordalInit, KeepsFixedNodesAndRejectsDisconnectedGraphs) {
  std::mt19937 rng(12);
  std::vector<Pose> truth;
  PoseGraph g = exact_graph(10, rng, truth);
  g.fixed = {3};
  g.nodes[3] = truth[3];
  chordal_initialisation(g);
  EXPECT_TRUE(g.nodes.at(3).isApprox(truth[3], 1e-15));
  EXPECT_LT((g.nodes.at(7).translation() - truth[7].translation()).norm(), 1e-8);

  g.nodes[99] = Pose::Identity();  // no edge reaches it
  EXPECT_THROW(chordal_initialisation(g), nb::Error);
}

// The exact graph plus `count` false loops between random nodes claiming the identity; returns their indices.
std::vector<size_t> add_false_loops(PoseGraph& g, int count, std::mt19937& rng) {
  std::uniform_int_distribution<int> pick(1, static_cast<int>(g.nodes.size()) - 1);
  std::vector<size_t> out;
  while (static_cast<int>(out.size()) < count) {
    Edge e;
    e.from = pick(rng);
    e.to = pick(rng);
    if (e.from == e.to) continue;
    e.information.diagonal() << 10, 20, 5, 400, 300, 100;
    e.kind = EdgeKind::loop;
    out.push_back(g.edges.size());
    g.edges.push_back(e);
  }
  return out;
}

double largest_position_error(const PoseGraph& g, const std::vector<Pose>& truth) {
  double worst = 0;
  for (const auto& [id, T] : g.nodes) worst = std::max(worst, (T.translation() - truth[id].translation()).norm());
  return worst;
}

TEST(ChordalInit, LeftOutEdgesAreNotUsed) {
  std::mt19937 rng(13);
  std::vector<Pose> truth;
  PoseGraph g = exact_graph(60, rng, truth);
  const std::vector<size_t> bad = add_false_loops(g, 3, rng);
  PoseGraph plain = g;
  chordal_initialisation(plain);
  EXPECT_GT(largest_position_error(plain, truth), 1.0);  // the false loops bend a least-squares start
  std::vector<bool> left_out(g.edges.size(), false);
  for (size_t k : bad) left_out[k] = true;
  chordal_initialisation(g, left_out);
  EXPECT_LT(largest_position_error(g, truth), 1e-8);
  EXPECT_THROW(chordal_initialisation(g, std::vector<bool>(2, false)), nb::Error);
}

TEST(ChordalInit, RobustStartLeavesOutExactlyTheContradictingLoops) {
  std::mt19937 rng(14);
  std::vector<Pose> truth;
  PoseGraph g = exact_graph(60, rng, truth);
  const std::vector<size_t> bad = add_false_loops(g, 4, rng);
  const std::vector<bool> left_out = robust_chordal_initialisation(g, 22.46, 8);
  std::vector<size_t> got;
  for (size_t k = 0; k < left_out.size(); ++k)
    if (left_out[k]) got.push_back(k);
  EXPECT_EQ(got, bad);
  EXPECT_LT(largest_position_error(g, truth), 1e-8);
}

}  // namespace
