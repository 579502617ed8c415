// The online back-end on real KITTI 07 ground truth with drifting window edges: a solve per accepted loop
// over the frames seen so far, the same optimum as the batch solve when the loop is last, and later
// frames carried by their odometry from the last optimised pose, warm starts within one revisit, and
// the rejections a light warm solve keeps.
#include <gtest/gtest.h>

#include "backend/pose_graph/online_backend.h"
#include "infer/window_graph.h"
#include "nb/base/error.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/geometry/so3.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"

namespace {

struct Drive {
  std::vector<nb::Pose> gt;
  nb::posegraph::PoseGraph odometry;  // exact window edges of a drifting trajectory
};

Drive drifting_drive(size_t frames) {
  Drive d;
  d.gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/07.txt"));
  d.gt.resize(frames);
  for (auto& p : d.gt) p.linear() = nb::so3::project_to_rotation(p.linear());
  d.gt = nb::se3::relative_to_first(d.gt);
  const nb::Pose bias = nb::se3::exp((nb::Vec6() << 0, 0, 0.01, 0, 2e-4, 0).finished());
  std::vector<nb::Pose> drifting{d.gt[0]};
  for (size_t k = 1; k < d.gt.size(); ++k) drifting.push_back(drifting.back() * d.gt[k - 1].inverse() * d.gt[k] * bias);
  std::vector<nb::WindowEdge> edges;
  for (int t = 0; t + 3 <= static_cast<int>(frames); ++t)
    for (const auto& [a, b] : nb::pose_edges(3))
      edges.push_back(
          {t, t + a, t + b, drifting[static_cast<size_t>(t + b)].inverse() * drifting[static_cast<size_t>(t + a)]});
  d.odometry = nb::build_window_graph(edges, 3, nb::EdgeNoise{}.information());
  return d;
}

// An exact loop edge between frames a < b, accepted at b.
nb::AcceptedLoop exact_loop(const Drive& d, int a, int b) {
  nb::posegraph::Edge e;
  e.from = a, e.to = b, e.kind = nb::posegraph::EdgeKind::loop;
  e.T_from_to = d.gt[static_cast<size_t>(a)].inverse() * d.gt[static_cast<size_t>(b)];
  e.information = nb::EdgeNoise{0.05, 0.002}.information();
  return {b, {e}};
}

TEST(OnlineBackend, OneSolvePerLoopOverTheFramesSoFar) {
  NB_REQUIRE_SHARED_DATA();
  const Drive d = drifting_drive(1101);  // KITTI 07 returns to its start around frame 1095
  const nb::posegraph::OptimiserOptions o;
  // Last loop at the last frame: the final solve is the batch solve of the whole graph.
  const auto online = nb::optimise_online(d.odometry, {exact_loop(d, 2, 600), exact_loop(d, 0, 1095)}, o);
  ASSERT_EQ(online.solves.size(), 2u);
  EXPECT_FALSE(online.solves[0].warm);
  EXPECT_GT(online.solves[1].start_rotation_deg, nb::kWarmStartMaxRotationDeg);  // a new revisit: 0.1 rad of drift
  EXPECT_FALSE(online.solves[1].warm);
  EXPECT_EQ(online.solves[0].frame, 600);
  EXPECT_EQ(online.solves[0].nodes, 601u);
  EXPECT_EQ(online.solves[1].nodes, 1096u);
  EXPECT_EQ(online.solves[1].loop_edges, 2u);
  // Frames after the last loop keep their odometry relative to it.
  const auto& nodes = online.graph.nodes;
  for (int k : {1096, 1100}) {
    const nb::Pose rel = nodes.at(1095).inverse() * nodes.at(k);
    const nb::Pose odo = d.odometry.nodes.at(1095).inverse() * d.odometry.nodes.at(k);
    EXPECT_LT((rel.matrix() - odo.matrix()).norm(), 1e-7) << k;  // round-off over a 1 km chain
  }
  // Loop closing removes the drift.
  const auto est = nb::posegraph::poses_in_id_order(online.graph);
  const double before = nb::evaluate_odometry(d.gt, nb::posegraph::poses_in_id_order(d.odometry)).ate_m;
  const double after = nb::evaluate_odometry(d.gt, est).ate_m;
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after, 0.3 * before) << "before " << before << " after " << after;
}

TEST(OnlineBackend, ManySolvesStayRigid) {
  NB_REQUIRE_SHARED_DATA();
  // 60 solves: carrying later frames by the composed corrections of all solves doubled the rotations'
  // round-off each time (found on a 1500-frame route: poses overflowed to inf after ~45 loops).
  const Drive d = drifting_drive(1000);
  std::vector<nb::AcceptedLoop> loops;
  for (int t = 300; t < 900; t += 10) loops.push_back(exact_loop(d, t - 250, t));
  std::vector<int> heard;  // the progress callback hears of every solve, in order, as it is done
  const auto online = nb::optimise_online(d.odometry, loops, nb::posegraph::OptimiserOptions{}, nb::WarmSolve::light,
                                          [&](const nb::OnlineSolve& s) { heard.push_back(s.frame); });
  ASSERT_EQ(online.solves.size(), 60u);
  ASSERT_EQ(heard.size(), 60u);
  for (size_t k = 0; k < heard.size(); ++k) EXPECT_EQ(heard[k], online.solves[k].frame);
  for (const auto& [id, T] : online.graph.nodes) {
    ASSERT_TRUE(T.matrix().allFinite()) << id;
    EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-6)
        << id;  // the chain's own
  }
}

// Loops every 10 frames of one revisit: after the first, each fits the estimate the last solve left, so the
// solve starts there, and ends where solves from auto's own start (chordal here) end.
TEST(OnlineBackend, LoopsOfOneRevisitStartWarmAtTheColdOptimum) {
  NB_REQUIRE_SHARED_DATA();
  const Drive d = drifting_drive(700);
  std::vector<nb::AcceptedLoop> loops;
  for (int t = 300; t < 500; t += 10) loops.push_back(exact_loop(d, t - 250, t));
  nb::posegraph::OptimiserOptions cold;
  cold.init = nb::posegraph::Initialisation::chordal;  // what auto chooses for each of these alone
  const auto warm = nb::optimise_online(d.odometry, loops, nb::posegraph::OptimiserOptions{});
  const auto reference = nb::optimise_online(d.odometry, loops, cold);
  ASSERT_EQ(warm.solves.size(), loops.size());
  EXPECT_FALSE(warm.solves[0].warm);
  int warm_iterations = 0, cold_iterations = 0;
  for (size_t k = 1; k < loops.size(); ++k) {
    EXPECT_TRUE(warm.solves[k].warm) << k;
    EXPECT_LT(warm.solves[k].start_rotation_deg, 1.0) << k;  // 0.66-0.77: the last optimum's own residual
    EXPECT_FALSE(reference.solves[k].warm) << k;
    warm_iterations += warm.solves[k].iterations;
    cold_iterations += reference.solves[k].iterations;
  }
  EXPECT_LT(warm_iterations, cold_iterations);
  // Both converged (to Ceres' function tolerance): the same cost, the same poses to centimetres over 0.7 km
  // (the drift they remove is metres).
  EXPECT_NEAR(warm.last.final_chi2, reference.last.final_chi2, 1e-4 * reference.last.final_chi2);
  double worst_m = 0, worst_rad = 0;
  for (const auto& [id, T] : reference.graph.nodes) {
    const nb::Pose delta = T.inverse() * warm.graph.nodes.at(id);
    worst_m = std::max(worst_m, delta.translation().norm());
    worst_rad = std::max(worst_rad, Eigen::AngleAxisd(delta.linear()).angle());
  }
  EXPECT_LT(worst_m, 0.03);  // measured 9 mm: the cost is flat to 1e-4 along the chain's long direction
  EXPECT_LT(worst_rad, 2e-4);
}

// A false loop inside a revisit (20 m off, its rotation right, so its solve is warm): the solve that meets it
// switches it off; every later light warm solve begins with it off and keeps it off, and ends where the full
// warm solves, which find it again each time, end, in fewer iterations.
TEST(OnlineBackend, LightWarmSolvesKeepTheLastSolvesRejections) {
  NB_REQUIRE_SHARED_DATA();
  const Drive d = drifting_drive(700);
  std::vector<nb::AcceptedLoop> loops;
  for (int t = 300; t < 500; t += 10) loops.push_back(exact_loop(d, t - 250, t));
  const size_t bad = 5;
  loops[bad].edges[0].T_from_to.translation() += Eigen::Vector3d(20, 0, 0);
  nb::posegraph::OptimiserOptions o;  // nb_infer's
  o.robust = nb::posegraph::RobustKernel::huber;
  o.reject_outlier_loops = true;
  const auto light = nb::optimise_online(d.odometry, loops, o, nb::WarmSolve::light);
  const auto full = nb::optimise_online(d.odometry, loops, o, nb::WarmSolve::full);
  ASSERT_EQ(light.solves.size(), loops.size());
  ASSERT_EQ(full.solves.size(), loops.size());
  EXPECT_TRUE(light.solves[bad].warm);
  EXPECT_EQ(light.solves[bad].loops_kept_off, 0);
  EXPECT_EQ(light.solves[bad].loops_off, 1);
  int light_iterations = 0, full_iterations = 0;
  for (size_t k = bad + 1; k < loops.size(); ++k) {
    EXPECT_TRUE(light.solves[k].warm) << k;
    EXPECT_EQ(light.solves[k].loops_kept_off, 1) << k;
    EXPECT_EQ(light.solves[k].loops_off, 1) << k;
    EXPECT_EQ(full.solves[k].loops_kept_off, 0) << k;
    EXPECT_EQ(full.solves[k].loops_off, 1) << k;
    light_iterations += light.solves[k].iterations;
    full_iterations += full.solves[k].iterations;
  }
  ASSERT_EQ(light.last.rejected_loops.size(), 1u);
  EXPECT_EQ(light.last.rejected_loops[0].to, loops[bad].frame);
  EXPECT_LT(light_iterations, full_iterations);
  EXPECT_NEAR(light.last.final_chi2, full.last.final_chi2, 1e-4 * full.last.final_chi2);
  double worst_m = 0;
  for (const auto& [id, T] : full.graph.nodes)
    worst_m = std::max(worst_m, (T.inverse() * light.graph.nodes.at(id)).translation().norm());
  EXPECT_LT(worst_m, 0.03);
}

TEST(OnlineBackend, LoopsOutOfOrderOrReachingAheadAreErrors) {
  NB_REQUIRE_SHARED_DATA();
  const Drive d = drifting_drive(700);
  const nb::posegraph::OptimiserOptions o;
  EXPECT_THROW(nb::optimise_online(d.odometry, {exact_loop(d, 2, 600), exact_loop(d, 1, 500)}, o), nb::Error);
  nb::AcceptedLoop ahead = exact_loop(d, 2, 600);
  ahead.frame = 400;
  EXPECT_THROW(nb::optimise_online(d.odometry, {ahead}, o), nb::Error);
}

}  // namespace
