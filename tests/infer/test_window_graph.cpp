// The front-end's windowed pose graph: edge directions, node initialisation and the loop edges,
// checked on exact window measurements taken from the real KITTI ground truth.
#include <gtest/gtest.h>

#include "backend/pose_graph/keyframe_graph.h"
#include "backend/pose_graph/optimiser.h"
#include "infer/loop_closing.h"
#include "infer/window_graph.h"
#include "nb/base/error.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/geometry/so3.h"
#include "nb/geometry/window_edges.h"
#include "nb/io/pose_io.h"
#include "nb/refine/keyframe_tracking.h"
#include "support/numerical_jacobian.h"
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
    for (size_t k = 0; k < gt.size(); ++k)
      EXPECT_LT((chain[k].matrix() - gt[k].matrix()).norm(), 1e-6) << "N " << N << " frame " << k;
    EXPECT_THROW(nb::chain_window_odometry({edges.begin(), edges.end() - 1}, N), nb::Error) << "N " << N;
  }
  EXPECT_THROW(nb::chain_window_odometry({}, 3), nb::Error);
}

// Key-frame tracking's graph: each frame's one edge from its key-frame (nb::keyframe_of), nodes composed along
// them; a frame with no edge, two edges, or an edge from a later frame is refused.
TEST(WindowGraph, TrackingGraphComposesEachFramesKeyframeEdge) {
  NB_REQUIRE_SHARED_DATA();
  auto gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  gt = relative_to_first(std::vector<nb::Pose>(gt.begin(), gt.begin() + 41));
  std::vector<nb::WindowEdge> edges;
  for (int j = static_cast<int>(gt.size()) - 1; j > 0; --j) {  // any order
    const int kf = nb::keyframe_of(j, 4);
    edges.push_back({kf, kf, j, gt[j].inverse() * gt[kf]});
  }
  EXPECT_EQ(nb::keyframe_of(4, 4), 0);  // a key-frame's edge is from the key-frame before it
  EXPECT_EQ(nb::keyframe_of(5, 4), 4);
  const nb::posegraph::PoseGraph g = nb::build_tracking_graph(edges, nb::Mat6::Identity());
  ASSERT_EQ(g.nodes.size(), gt.size());
  ASSERT_EQ(g.edges.size(), gt.size() - 1);
  for (const auto& [id, T] : g.nodes) EXPECT_LT((T.matrix() - gt[id].matrix()).norm(), 1e-6) << "node " << id;
  auto gap = edges;
  gap.erase(gap.begin() + 20);
  EXPECT_THROW(nb::build_tracking_graph(gap, nb::Mat6::Identity()), nb::Error);
  auto twice = edges;
  twice.push_back(edges.back());
  EXPECT_THROW(nb::build_tracking_graph(twice, nb::Mat6::Identity()), nb::Error);
  auto backwards = edges;
  backwards.front().from = backwards.front().to;
  EXPECT_THROW(nb::build_tracking_graph(backwards, nb::Mat6::Identity()), nb::Error);
}

TEST(WindowGraph, LoopEdgeCorrectsDriftedOdometry) {
  NB_REQUIRE_SHARED_DATA();
  // KITTI 07 returns to its start around frame 1090: drifted window edges plus one exact loop edge.
  auto gt = relative_to_first(nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt")));
  // A drifting odometry (1% scale, a yaw bias) that the window edges measure exactly.
  const nb::Pose bias = nb::se3::exp((nb::Vec6() << 0, 0, 0.01, 0, 2e-4, 0).finished());
  std::vector<nb::Pose> drifting{gt[0]};
  for (size_t k = 1; k < gt.size(); ++k) drifting.push_back(drifting.back() * gt[k - 1].inverse() * gt[k] * bias);
  nb::posegraph::PoseGraph g =
      nb::build_window_graph(perfect_window_edges(drifting, 3), 3, nb::EdgeNoise{}.information());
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

// The key-frame graph (backend/pose_graph/keyframe_graph.h) of a drifting tracking graph on KITTI 07 with one
// exact loop between two non-key-frames: a quarter of the nodes, the frames placed back exactly, loops merged
// per key-frame, and the same correction of the drift as the whole graph's solve.
TEST(WindowGraph, KeyframeGraphSolvesLikeTheWholeTrackingGraph) {
  NB_REQUIRE_SHARED_DATA();
  auto gt = relative_to_first(nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt")));
  const nb::Pose bias = nb::se3::exp((nb::Vec6() << 0, 0, 0.01, 0, 2e-4, 0).finished());
  std::vector<nb::Pose> drifting{gt[0]};
  for (size_t k = 1; k < gt.size(); ++k) drifting.push_back(drifting.back() * gt[k - 1].inverse() * gt[k] * bias);
  const int n = static_cast<int>(gt.size());
  std::vector<nb::WindowEdge> edges;
  for (int j = 1; j < n; ++j) {
    const int kf = nb::keyframe_of(j, 4);
    edges.push_back({kf, kf, j, drifting[j].inverse() * drifting[kf]});
  }
  nb::posegraph::PoseGraph whole = nb::build_tracking_graph(edges, nb::EdgeNoise{}.information());
  const nb::KeyframeGraph kg = nb::keyframe_graph(whole);
  EXPECT_EQ(kg.graph.nodes.size(), static_cast<size_t>((n - 2) / 4 + 1));
  EXPECT_EQ(kg.graph.edges.size(), kg.graph.nodes.size() - 1);
  EXPECT_EQ(kg.keyframe(1095), 1092);
  const auto placed = nb::poses_of_all_frames(kg, kg.graph.nodes);
  ASSERT_EQ(placed.size(), gt.size());
  for (int k = 0; k < n; ++k) EXPECT_LT((placed[k].matrix() - drifting[k].matrix()).norm(), 1e-6) << "frame " << k;

  const auto loop_edge = [&](int a, int b) {
    nb::posegraph::Edge e;
    e.from = a, e.to = b, e.T_from_to = gt[a].inverse() * gt[b], e.kind = nb::posegraph::EdgeKind::loop;
    e.information = nb::EdgeNoise{0.05, 0.002}.information();
    return e;
  };
  const std::vector<nb::AcceptedLoop> loops{{1093, {loop_edge(1, 1093)}},
                                            {1095, {loop_edge(1, 1095)}},
                                            {1099, {loop_edge(1097, 1099)}}};  // the last within one key-frame's frames
  const auto moved = nb::loops_on_keyframes(kg, loops);
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_EQ(moved[0].frame, 1092);
  // Both loops land on the pair (0, 1092): one edge, the geodesic midpoint of the two moved measurements (equal
  // information), with their information summed.
  ASSERT_EQ(moved[0].edges.size(), 1u);
  EXPECT_EQ(moved[0].edges[0].from, 0);
  EXPECT_EQ(moved[0].edges[0].to, 1092);
  const auto alone = [&](int frame) {
    return nb::loops_on_keyframes(kg, {{frame, {loop_edge(1, frame)}}})[0].edges[0];
  };
  const nb::Pose T_a = alone(1093).T_from_to, T_b = alone(1095).T_from_to, T = moved[0].edges[0].T_from_to;
  EXPECT_GT(nb::se3::log(T_a.inverse() * T_b).norm(), 1e-4) << "the two moved loops should differ (drift)";
  EXPECT_LT((nb::se3::log(T_a.inverse() * T) - nb::se3::log(T.inverse() * T_b)).norm(), 1e-6);
  EXPECT_LT((moved[0].edges[0].information - 2 * loop_edge(1, 1093).information).norm(), 1e-9);

  nb::posegraph::OptimiserOptions o;
  whole.edges.push_back(loop_edge(1, 1095));
  nb::posegraph::optimise(whole, o);
  nb::posegraph::PoseGraph reduced = kg.graph;
  reduced.edges.push_back(alone(1095));
  nb::posegraph::optimise(reduced, o);
  const double before = nb::evaluate_odometry(gt, drifting).ate_m;
  const double after_whole = nb::evaluate_odometry(gt, nb::posegraph::poses_in_id_order(whole)).ate_m;
  const double after_reduced = nb::evaluate_odometry(gt, nb::poses_of_all_frames(kg, reduced.nodes)).ate_m;
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after_whole, 0.3 * before);
  EXPECT_NEAR(after_reduced, after_whole, 0.05 * after_whole) << "before " << before;
}

// Every other key-frame a node (keyframe_graph's `every`): the frames still placed exactly, an edge between
// two kept key-frames the chain of tracking edges composed, its covariance the first-order propagation
// computed here from central differences (the shared numerical-Jacobian helper), and a loop moved onto them.
TEST(WindowGraph, KeyframeGraphOfEveryOtherKeyframeComposesTheChainAndItsCovariance) {
  NB_REQUIRE_SHARED_DATA();
  auto gt = relative_to_first(nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt")));
  gt.resize(400);
  const int n = static_cast<int>(gt.size());
  std::vector<nb::WindowEdge> edges;
  for (int j = 1; j < n; ++j) {
    const int kf = nb::keyframe_of(j, 4);
    edges.push_back({kf, kf, j, gt[j].inverse() * gt[kf]});
  }
  const nb::posegraph::PoseGraph whole = nb::build_tracking_graph(edges, nb::EdgeNoise{0.05, 0.004}.information());
  const nb::KeyframeGraph kg = nb::keyframe_graph(whole, 2);
  ASSERT_EQ(kg.graph.nodes.size(), static_cast<size_t>(((n - 2) / 4 + 1 + 1) / 2));
  EXPECT_TRUE(kg.graph.nodes.count(8) && !kg.graph.nodes.count(4));
  EXPECT_EQ(kg.keyframe(4), 0);
  EXPECT_EQ(kg.keyframe(13), 8);
  const auto placed = nb::poses_of_all_frames(kg, kg.graph.nodes);
  ASSERT_EQ(placed.size(), gt.size());
  for (int k = 0; k < n; ++k) EXPECT_LT((placed[k].matrix() - gt[k].matrix()).norm(), 1e-6) << "frame " << k;

  const nb::posegraph::Edge* e08 = nullptr;
  for (const auto& e : kg.graph.edges)
    if (e.from == 0 && e.to == 8) e08 = &e;
  ASSERT_NE(e08, nullptr);
  EXPECT_LT((e08->T_from_to.matrix() - (gt[0].inverse() * gt[8]).matrix()).norm(), 1e-9);
  const nb::Pose T04 = gt[0].inverse() * gt[4], T48 = gt[4].inverse() * gt[8];
  const auto J = nb::test::numerical_jacobian<12>([&](const Eigen::Matrix<double, 12, 1>& d) {
    const nb::Vec6 d1 = d.head<6>(), d2 = d.tail<6>();
    return nb::se3::log(e08->T_from_to.inverse() * T04 * nb::se3::exp(d1) * T48 * nb::se3::exp(d2));
  });
  const nb::Mat6 sigma = nb::EdgeNoise{0.05, 0.004}.information().inverse();
  const nb::Mat6 expected =
      J.leftCols<6>() * sigma * J.leftCols<6>().transpose() + J.rightCols<6>() * sigma * J.rightCols<6>().transpose();
  const nb::Mat6 got = e08->information.inverse();
  EXPECT_LT((got - expected).norm(), 1e-6 * expected.norm()) << got << "\n" << expected;
  EXPECT_GT((got - 2 * sigma).norm(), 1e-3 * sigma.norm()) << "the rotation's share moves into the translation";

  nb::posegraph::Edge loop;
  loop.from = 1, loop.to = 390, loop.T_from_to = gt[1].inverse() * gt[390], loop.kind = nb::posegraph::EdgeKind::loop;
  loop.information = nb::Mat6::Identity();
  const auto moved = nb::loops_on_keyframes(kg, {{390, {loop}}});
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_EQ(moved[0].edges[0].from, 0);
  EXPECT_EQ(moved[0].edges[0].to, kg.keyframe(390));
  const nb::Pose expected_loop = gt[0].inverse() * gt[static_cast<size_t>(kg.keyframe(390))];
  EXPECT_LT((moved[0].edges[0].T_from_to.matrix() - expected_loop.matrix()).norm(), 1e-6);
  EXPECT_THROW(nb::keyframe_graph(whole, 0), nb::Error);
}

}  // namespace
