// The optimiser on the shared benchmarks against their published optima (sum e^T Omega e, GTSAM
// convention), the gauge, trust-region strategies, the starts (odometry, chordal, the default auto),
// and non-finite input.
#include <gtest/gtest.h>

#include <limits>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "nb/base/error.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace {
using namespace nb::posegraph;

PoseGraph load(const std::string& name) { return read_g2o(nb::test::shared_data("posegraph/" + name + ".g2o")).graph; }

OptimiserReport run(PoseGraph& g, Initialisation init, TrustRegion tr = TrustRegion::levenberg_marquardt) {
  OptimiserOptions o;
  o.init = init;
  o.trust_region = tr;
  o.threads = 2;
  return optimise(g, o);
}

TEST(Optimiser, ParkingGarageReachesThePublishedOptimum) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("parking-garage");
  const nb::Pose first = g.nodes.begin()->second;
  const OptimiserReport r = run(g, Initialisation::odometry);
  EXPECT_NEAR(r.final_chi2, 1.2684, 0.005 * 1.2684);
  EXPECT_EQ(r.termination, "convergence");
  EXPECT_EQ(r.nodes, 1661u);
  EXPECT_EQ(r.edges, 6275u);
  EXPECT_NEAR(r.final_chi2, graph_chi2(g), 1e-9 * r.final_chi2);  // report agrees with an independent sum
  EXPECT_TRUE(g.nodes.begin()->second.isApprox(first, 1e-15));    // the gauge node did not move
}

TEST(Optimiser, Sphere2500ReachesThePublishedOptimumFromOdometry) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("sphere2500");
  const OptimiserReport r = run(g, Initialisation::odometry);
  EXPECT_GT(r.initial_chi2, 1e6);
  EXPECT_NEAR(r.final_chi2, 1.3515e3, 0.005 * 1.3515e3);
}

// From odometry both stop in a local minimum (torus3D at ~2.5x the optimum after ~27 s, bench_posegraph);
// the default start is chordal for graphs with loops.
TEST(Optimiser, Torus3DReachesThePublishedOptimumByDefault) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("torus3D");
  const OptimiserReport r = run(g, Initialisation::automatic);
  EXPECT_EQ(r.init, Initialisation::chordal);
  EXPECT_NEAR(r.final_chi2, 2.4235e4, 0.005 * 2.4235e4);
  EXPECT_LT(r.initial_chi2, r.init_chi2);  // chordal start already far better than odometry
}

TEST(Optimiser, CubicleWithPsdProjectionReachesThePublishedOptimumByDefault) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("cubicle");
  const OptimiserReport r = run(g, Initialisation::automatic);
  EXPECT_EQ(r.init, Initialisation::chordal);
  EXPECT_EQ(r.projected_information, 5021);  // the MANIFEST's count of indefinite matrices
  EXPECT_NEAR(r.final_chi2, 2.75e3, 0.01 * 2.75e3);
}

TEST(Optimiser, AutoKeepsAWarmStartAndTheGivenPosesWithoutLoops) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("smallGrid3D");
  const OptimiserReport first = run(g, Initialisation::automatic);
  EXPECT_EQ(first.init, Initialisation::chordal);
  const OptimiserReport again = run(g, Initialisation::automatic);  // the optimum fits better than chordal
  EXPECT_EQ(again.init, Initialisation::odometry);
  EXPECT_NEAR(again.initial_chi2, first.final_chi2, 1e-9 * first.final_chi2);
  EXPECT_NEAR(again.final_chi2, first.final_chi2, 1e-6 * first.final_chi2);

  PoseGraph chain = read_g2o(nb::test::shared_data("posegraph/tinyGrid3D.g2o"), 1000).graph;  // all edges local
  EXPECT_EQ(run(chain, Initialisation::automatic).init, Initialisation::odometry);
}

TEST(Optimiser, DoglegOdometryAndChordalAgreeOnSmallGrid) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph a = load("smallGrid3D"), b = a, c = a;
  const double lm = run(a, Initialisation::odometry).final_chi2;
  const double dogleg = run(b, Initialisation::odometry, TrustRegion::dogleg).final_chi2;
  const double chordal = run(c, Initialisation::chordal).final_chi2;
  EXPECT_NEAR(dogleg, lm, 1e-4 * lm);
  EXPECT_NEAR(chordal, lm, 1e-4 * lm);
  for (const auto& [id, T] : a.nodes) EXPECT_LT((c.nodes.at(id).translation() - T.translation()).norm(), 1e-3);
}

TEST(Optimiser, FixTagsSetTheGauge) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("tinyGrid3D");
  g.fixed = {4};
  const nb::Pose fixed = g.nodes.at(4);
  run(g, Initialisation::odometry);
  EXPECT_TRUE(g.nodes.at(4).isApprox(fixed, 1e-15));
  EXPECT_FALSE(g.nodes.at(0).isApprox(nb::Pose::Identity(), 1e-6));
}

// A non-finite residual once stopped Ceres without a word, and made the robust annealing schedule
// grow without bound; it is a named error, whatever the options.
TEST(Optimiser, NonFiniteResidualsAreNamedErrors) {
  NB_REQUIRE_SHARED_DATA();
  for (RobustKernel robust : {RobustKernel::none, RobustKernel::huber}) {
    for (Initialisation init : {Initialisation::odometry, Initialisation::automatic}) {
      PoseGraph g = load("tinyGrid3D");
      g.edges[3].information(0, 0) = std::numeric_limits<double>::infinity();
      OptimiserOptions o;
      o.init = init;
      o.robust = robust;
      o.robust_on = RobustOn::all;
      const std::string message = nb::test::error_message([&] { optimise(g, o); });
      EXPECT_NE(message.find("edge 3 ("), std::string::npos) << message;
      EXPECT_NE(message.find("non-finite residual"), std::string::npos) << message;
    }
    PoseGraph g = load("tinyGrid3D");
    g.nodes.at(5).translation().x() = std::numeric_limits<double>::quiet_NaN();
    OptimiserOptions o;
    o.init = Initialisation::odometry;
    o.robust = robust;
    EXPECT_NE(nb::test::error_message([&] { optimise(g, o); }).find("non-finite residual"), std::string::npos);
  }
}

TEST(Optimiser, InvalidGraphsAreErrors) {
  PoseGraph g;
  OptimiserOptions o;
  EXPECT_THROW(optimise(g, o), nb::Error);
  g.nodes[0] = nb::Pose::Identity();
  Edge e;
  e.to = 3;
  g.edges.push_back(e);
  EXPECT_THROW(optimise(g, o), nb::Error);
}

}  // namespace
