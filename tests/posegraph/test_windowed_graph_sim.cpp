// Paper-shaped windowed graphs (N = 3) built from the real KITTI-00 ground truth with simulated drift:
// graph structure, loop closure bringing the ATE far below the drift, and robust options (annealed
// kernels, loop rejection) keeping it there when false loops are injected.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "backend/pose_graph/optimiser.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"
#include "support/windowed_graph_sim.h"

namespace {
using namespace nb::posegraph;
using nb::test::make_windowed_graph;
using nb::test::WindowedGraph;
using nb::test::WindowedGraphOptions;

// The first 1700 frames of KITTI 00: the drive returns to its start at frames ~1550-1650, which
// gives loops (one per 5 frames there) and keeps the test fast; all 4541 frames are in bench_posegraph.
std::vector<nb::Pose> kitti00_prefix() {
  std::vector<nb::Pose> gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  gt.resize(1700);
  return gt;
}

WindowedGraphOptions simulation(int false_loops, unsigned seed) {
  WindowedGraphOptions w;
  w.loop_stride = 5;
  w.false_loops = false_loops;
  w.seed = seed;
  return w;
}

double ate(const std::vector<nb::Pose>& gt, const PoseGraph& g) {
  return nb::evaluate_odometry(gt, poses_in_id_order(g), nb::MetricOptions{}).ate_m;
}

OptimiserOptions options(RobustKernel robust = RobustKernel::none) {
  OptimiserOptions o;
  o.robust = robust;
  o.threads = 2;
  return o;
}

TEST(WindowedGraph, HasThePaperShape) {
  NB_REQUIRE_SHARED_DATA();
  const std::vector<nb::Pose> gt = kitti00_prefix();
  const WindowedGraphOptions w = simulation(2, 1);
  const WindowedGraph wg = make_windowed_graph(gt, w);
  const PoseGraph& g = wg.graph;
  EXPECT_EQ(g.nodes.size(), gt.size());
  std::map<int, int> degree;
  size_t local = 0;
  for (const Edge& e : g.edges) {
    if (e.kind == EdgeKind::local) {
      ++local;
      ++degree[e.from];
      ++degree[e.to];
      EXPECT_LE(std::abs(e.from - e.to), w.window - 1);
    }
  }
  EXPECT_EQ(local, (gt.size() - w.window + 1) * w.window * (w.window - 1));  // N(N-1) per window
  EXPECT_EQ(degree[1000], 12);                                               // interior node, N = 3
  EXPECT_GE(wg.true_loops.size(), 10u);
  for (size_t k : wg.true_loops) {
    const Edge& e = g.edges[k];
    EXPECT_EQ(e.kind, EdgeKind::loop);
    EXPECT_GE(e.to - e.from, w.loop_min_gap);
    EXPECT_LT((gt[e.from].translation() - gt[e.to].translation()).norm(), w.loop_radius);
  }
  ASSERT_EQ(wg.false_loops.size(), 2u);
  for (size_t k : wg.false_loops) {
    const Edge& e = g.edges[k];
    EXPECT_GT((gt[e.from].translation() - gt[e.to].translation()).norm(), w.false_loop_min_distance);
  }
}

// One fixture run per configuration: drifted start, clean optimum, false loops with each option.
class KittiLoops : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (nb::test::shared_data_dir().empty()) return;
    gt_ = new std::vector<nb::Pose>(kitti00_prefix());
    clean_ = new WindowedGraph(make_windowed_graph(*gt_, simulation(0, 1)));
    dirty_ = new WindowedGraph(make_windowed_graph(*gt_, simulation(3, 1)));
  }
  static void TearDownTestSuite() {
    delete gt_;
    delete clean_;
    delete dirty_;
  }
  void SetUp() override { NB_REQUIRE_SHARED_DATA(); }
  static std::vector<nb::Pose>* gt_;
  static WindowedGraph *clean_, *dirty_;
};
std::vector<nb::Pose>* KittiLoops::gt_ = nullptr;
WindowedGraph* KittiLoops::clean_ = nullptr;
WindowedGraph* KittiLoops::dirty_ = nullptr;

// The whole KITTI-00-sized graph (4541 nodes, ~27k edges, a few dozen loops).
TEST(WindowedGraph, TrueLoopsBringTheKitti00AteFarBelowTheDrift) {
  NB_REQUIRE_SHARED_DATA();
  const std::vector<nb::Pose> gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  PoseGraph g = make_windowed_graph(gt, WindowedGraphOptions{}).graph;
  EXPECT_EQ(g.nodes.size(), 4541u);
  const double drifted = ate(gt, g);
  const OptimiserReport r = optimise(g, options());
  const double closed = ate(gt, g);
  EXPECT_GT(drifted, 50.0);
  EXPECT_LT(closed, 0.05 * drifted) << "drifted " << drifted;
  EXPECT_EQ(r.termination, "convergence");
}

TEST_F(KittiLoops, FalseLoopsHurtAPlainSolveAndRobustOptionsUndoIt) {
  PoseGraph clean = clean_->graph;
  optimise(clean, options());
  const double reference = ate(*gt_, clean);

  PoseGraph plain = dirty_->graph;
  optimise(plain, options());
  const double corrupted = ate(*gt_, plain);
  EXPECT_GT(corrupted, 5 * reference) << "the false loops should matter";

  for (RobustKernel k : {RobustKernel::huber, RobustKernel::cauchy}) {
    PoseGraph g = dirty_->graph;
    optimise(g, options(k));
    EXPECT_LT(ate(*gt_, g), 2 * reference + 0.5) << robust_kernel_name(k) << " (plain: " << corrupted << ")";
  }
}

TEST_F(KittiLoops, RejectionSwitchesOffExactlyTheFalseLoops) {
  PoseGraph g = dirty_->graph;
  OptimiserOptions o = options(RobustKernel::huber);
  o.reject_outlier_loops = true;
  const OptimiserReport r = optimise(g, o);
  std::vector<size_t> rejected;
  for (const RejectedLoop& l : r.rejected_loops) rejected.push_back(l.edge);
  std::sort(rejected.begin(), rejected.end());
  EXPECT_EQ(rejected, dirty_->false_loops);

  PoseGraph clean = clean_->graph;
  optimise(clean, options());
  EXPECT_LT(ate(*gt_, g), 1.2 * ate(*gt_, clean) + 0.1);
}

}  // namespace
