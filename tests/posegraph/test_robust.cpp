// Robust kernels on |L^T e|^2 with the scale in units of |L^T e|, the annealing schedule, the loop
// rejection rule, and the default robust back-end on a KITTI-00 windowed graph with false loops.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/robust.h"
#include "nb/base/error.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"
#include "support/test_data.h"
#include "support/windowed_graph_sim.h"

namespace {
using namespace nb::posegraph;

double rho(RobustKernel k, double scale, double s) {
  double out[3];
  make_loss(k, scale)->Evaluate(s, out);
  return out[0];
}

TEST(Robust, HuberIsQuadraticInsideTheScaleAndLinearOutside) {
  const double a = 3.5;
  EXPECT_DOUBLE_EQ(rho(RobustKernel::huber, a, 4.0), 4.0);                     // |r| = 2 < a
  EXPECT_DOUBLE_EQ(rho(RobustKernel::huber, a, 100.0), 2 * a * 10.0 - a * a);  // |r| = 10
}

TEST(Robust, CauchyIsTheLogKernel) {
  const double a = 2.0;
  EXPECT_NEAR(rho(RobustKernel::cauchy, a, 9.0), a * a * std::log1p(9.0 / (a * a)), 1e-12);
}

TEST(Robust, NoneHasNoLossAndNamesParse) {
  EXPECT_EQ(make_loss(RobustKernel::none, 1.0), nullptr);
  EXPECT_EQ(parse_robust_kernel("cauchy"), RobustKernel::cauchy);
  EXPECT_EQ(robust_kernel_name(parse_robust_kernel("huber")), "huber");
  EXPECT_EQ(parse_robust_on("all"), RobustOn::all);
  EXPECT_THROW(parse_robust_kernel("tukey"), nb::Error);
  EXPECT_THROW(make_loss(RobustKernel::huber, 0.0), nb::Error);
}

TEST(Robust, AnnealingGoesFromStartDownToTarget) {
  const std::vector<double> s = annealing_scales(1000.0, 3.5, 4.0);
  ASSERT_GE(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s.front(), 1000.0);
  EXPECT_DOUBLE_EQ(s.back(), 3.5);
  for (size_t k = 1; k + 1 < s.size(); ++k) EXPECT_DOUBLE_EQ(s[k], s[k - 1] / 4.0);
  EXPECT_GT(s[s.size() - 2], 3.5 * 4.0);  // no stage closer to the target than one factor
  EXPECT_EQ(annealing_scales(2.0, 3.5, 4.0), std::vector<double>{3.5});
}

TEST(Robust, AnnealingRefusesANonFiniteStart) {  // it would never reach the target
  EXPECT_THROW(annealing_scales(std::numeric_limits<double>::infinity(), 3.5, 4.0), nb::Error);
  EXPECT_THROW(annealing_scales(std::nan(""), 3.5, 4.0), nb::Error);
}

TEST(Robust, RejectionSwitchesOffTheWorstLoopsAndBackThoseThatFit) {
  std::vector<Edge> edges(7);
  for (Edge& e : edges) e.kind = EdgeKind::loop;
  edges[6].kind = EdgeKind::local;
  // worst 1000; 200 within a factor 10 of it; 50 above the threshold but strained, not the worst;
  // 5 fits; a switched-off loop at 10 fits again, one at 30 does not; a local edge is never touched.
  const std::vector<double> chi2 = {1000, 200, 50, 5, 10, 30, 1e9};
  std::vector<bool> off = {false, false, false, false, true, true, false};
  EXPECT_TRUE(update_rejected_loops(edges, chi2, 22.46, off));
  EXPECT_EQ(off, (std::vector<bool>{true, true, false, false, false, true, false}));
  std::vector<bool> again = off;  // the next round, same residuals: the worst active loop is now 50
  EXPECT_TRUE(update_rejected_loops(edges, chi2, 22.46, again));
  EXPECT_EQ(again, (std::vector<bool>{true, true, true, false, false, true, false}));
  EXPECT_FALSE(update_rejected_loops(edges, chi2, 22.46, again));
}

// The first 1700 frames of KITTI 00 (the drive returns to its start at ~1550-1650): true loops every
// 5 frames there, and 3 false loops between far-apart frames.
class RobustKitti : public ::testing::Test {
 protected:
  void SetUp() override {
    NB_REQUIRE_SHARED_DATA();
    gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
    gt.resize(1700);
    nb::test::WindowedGraphOptions w;
    w.loop_stride = 5;
    clean = nb::test::make_windowed_graph(gt, w);
    w.false_loops = 3;
    dirty = nb::test::make_windowed_graph(gt, w);
  }
  double ate(const PoseGraph& g) const {
    return nb::evaluate_odometry(gt, poses_in_id_order(g), nb::MetricOptions{}).ate_m;
  }
  static OptimiserOptions robust(Initialisation init) {
    OptimiserOptions o;
    o.init = init;
    o.robust = RobustKernel::huber;
    o.reject_outlier_loops = true;
    o.threads = 2;
    return o;
  }
  std::vector<nb::Pose> gt;
  nb::test::WindowedGraph clean, dirty;
};

// From either start, Huber + rejection switches off exactly the false loops (every true loop kept) and
// ends at the clean solve's ATE; the default start does it in about the clean solve's iterations.
TEST_F(RobustKitti, RejectsExactlyTheFalseLoopsAtTheCleanAteAndCost) {
  PoseGraph reference = clean.graph;
  OptimiserOptions plain;
  plain.threads = 2;
  const OptimiserReport clean_report = optimise(reference, plain);
  const double clean_ate = ate(reference);
  ASSERT_GE(dirty.true_loops.size(), 10u);
  for (Initialisation init : {Initialisation::odometry, Initialisation::automatic}) {
    PoseGraph g = dirty.graph;
    const OptimiserReport r = optimise(g, robust(init));
    std::vector<size_t> rejected;
    for (const RejectedLoop& l : r.rejected_loops) rejected.push_back(l.edge);
    std::sort(rejected.begin(), rejected.end());
    EXPECT_EQ(rejected, dirty.false_loops) << initialisation_name(init);
    EXPECT_LT(ate(g), 1.05 * clean_ate + 0.02) << initialisation_name(init) << ", clean " << clean_ate;
    if (init == Initialisation::automatic) {
      EXPECT_EQ(r.init, Initialisation::chordal);
      EXPECT_EQ(r.left_out_at_start, 3);  // the robust chordal start already leaves them out
      EXPECT_LE(r.iterations, clean_report.iterations + 3) << "clean " << clean_report.iterations;
    }
  }
}

}  // namespace
