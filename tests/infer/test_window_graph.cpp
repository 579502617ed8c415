// The front-end's windowed pose graph: edge directions, node initialisation and the loop edges,
// checked on exact window measurements taken from the real KITTI ground truth.
#include <gtest/gtest.h>

#include "backend/pose_graph/optimiser.h"
#include "infer/loop_closing.h"
#include "infer/window_graph.h"
#include "nb/base/error.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/geometry/so3.h"
#include "nb/geometry/window_edges.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"

namespace {

// What a perfect pose net says for every window of N frames: T_to_from = T_world_to^-1 T_world_from, in
// pose_edges order.
std::vector<nb::WindowEdge> perfect_window_edges(const std::vector<nb::Pose>& T_w, int N) {
  std::vector<nb::WindowEdge> edges;
  for (int t = 0; t + N <= static_cast<int>(T_w.size()); ++t)
    for (const auto& [a, b] : nb::pose_edges(N)) edges.push_back({t, t + a, t + b, T_w[t + b].inverse() * T_w[t + a]});
  return edges;
}

// Relative to the first pose, rotations made orthonormal (KITTI's are so only to ~1e-7, which the
// rigid inverses of a chain would accumulate).
std::vector<nb::Pose> relative_to_first(std::vector<nb::Pose> T) {
  for (auto& p : T) p.linear() = nb::so3::project_to_rotation(p.linear());
  return nb::se3::relative_to_first(T);
}

TEST(WindowGraph, PerfectEdgesReproduceTheTrajectoryWithZeroError) {
  NB_REQUIRE_SHARED_DATA();
  auto gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt"));
  gt = relative_to_first(std::vector<nb::Pose>(gt.begin() + 100, gt.begin() + 400));
  for (int N : {2, 3, 5}) {
    const auto edges = perfect_window_edges(gt, N);
    ASSERT_EQ(edges.size(), (gt.size() - N + 1) * N * (N - 1));
    const nb::posegraph::PoseGraph g = nb::build_window_graph(edges, N, nb::Mat6::Identity());
    ASSERT_EQ(g.nodes.size(), gt.size()) << "N " << N;
    for (const auto& [id, T] : g.nodes) EXPECT_LT((T.matrix() - gt[id].matrix()).norm(), 1e-6) << "node " << id;
    // Every edge is consistent with the nodes: e = log(T_i_j^-1 T_world_i^-1 T_world_j) = 0.
    for (const auto& e : g.edges)
      EXPECT_LT(nb::se3::log(e.T_from_to.inverse() * g.nodes.at(e.from).inverse() * g.nodes.at(e.to)).norm(), 1e-6);
    if (N == 3) {  // an interior node of a 3-window graph has 12 edges, as the paper's figure
      int at_node = 0;
      for (const auto& e : g.edges) at_node += e.from == 150 || e.to == 150;
      EXPECT_EQ(at_node, 12);
    }
  }
}

// The chain the validation scores and the graph's nodes start from: every frame, the last N - 2 (where no
// window starts) through the last window's edges (p, 0); edges that are not whole windows are refused.
TEST(WindowGraph, ChainedOdometryCoversEveryFrame) {
  NB_REQUIRE_SHARED_DATA();
  auto gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  gt = relative_to_first(std::vector<nb::Pose>(gt.begin(), gt.begin() + 60));
  for (int N : {2, 3, 4, 5}) {
    const auto edges = perfect_window_edges(gt, N);
    const auto chain = nb::chain_window_odometry(edges, N);
    ASSERT_EQ(chain.size(), gt.size()) << "N " << N;
    for (size_t k = 0; k < gt.size(); ++k) EXPECT_LT((chain[k].matrix() - gt[k].matrix()).norm(), 1e-6) << "N " << N << " frame " << k;
    EXPECT_THROW(nb::chain_window_odometry({edges.begin(), edges.end() - 1}, N), nb::Error) << "N " << N;
  }
  EXPECT_THROW(nb::chain_window_odometry({}, 3), nb::Error);
}

TEST(WindowGraph, LoopEdgeCorrectsDriftedOdometry) {
  NB_REQUIRE_SHARED_DATA();
  // KITTI 07 returns to its start around frame 1090: drifted window edges plus one exact loop edge.
  auto gt = relative_to_first(nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt")));
  // A drifting odometry (1% scale, a yaw bias) that the window edges measure exactly.
  const nb::Pose bias = nb::se3::exp((nb::Vec6() << 0, 0, 0.01, 0, 2e-4, 0).finished());
  std::vector<nb::Pose> drifting{gt[0]};
  for (size_t k = 1; k < gt.size(); ++k) drifting.push_back(drifting.back() * gt[k - 1].inverse() * gt[k] * bias);
  nb::posegraph::PoseGraph g = nb::build_window_graph(perfect_window_edges(drifting, 3), 3, nb::EdgeNoise{}.information());
  const auto drifted = nb::posegraph::poses_in_id_order(g);
  nb::place::Loop loop;
  loop.earlier = 0;
  loop.later = 1095;
  loop.T_earlier_later = gt[0].inverse() * gt[1095];
  loop.metric = true;
  g.edges.push_back(nb::pnp_loop_edge(loop, nb::EdgeNoise{0.05, 0.002}.information()));
  ASSERT_EQ(g.edges.back().kind, nb::posegraph::EdgeKind::loop);
  nb::posegraph::OptimiserOptions o;
  nb::posegraph::optimise(g, o);
  const auto fixed = nb::posegraph::poses_in_id_order(g);
  const double before = nb::evaluate_odometry(gt, drifted).ate_m;
  const double after = nb::evaluate_odometry(gt, fixed).ate_m;
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after, 0.3 * before) << "before " << before << " after " << after;
}

}  // namespace
