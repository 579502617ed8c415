// The optimiser on the shared benchmarks against their published optima (sum e^T Omega e, GTSAM
// convention), the gauge, trust-region strategies, and odometry vs chordal starts.
#include <gtest/gtest.h>

#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "nb/base/error.h"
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
  EXPECT_TRUE(g.nodes.begin()->second.isApprox(first, 1e-15));  // the gauge node did not move
}

TEST(Optimiser, Sphere2500ReachesThePublishedOptimumFromOdometry) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("sphere2500");
  const OptimiserReport r = run(g, Initialisation::odometry);
  EXPECT_GT(r.initial_chi2, 1e6);
  EXPECT_NEAR(r.final_chi2, 1.3515e3, 0.005 * 1.3515e3);
}

TEST(Optimiser, Torus3DReachesThePublishedOptimumFromChordal) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("torus3D");
  const OptimiserReport r = run(g, Initialisation::chordal);
  EXPECT_NEAR(r.final_chi2, 2.4235e4, 0.005 * 2.4235e4);
  EXPECT_LT(r.initial_chi2, r.init_chi2);  // chordal start already far better than odometry
}

TEST(Optimiser, CubicleWithPsdProjectionReachesThePublishedOptimum) {
  NB_REQUIRE_SHARED_DATA();
  PoseGraph g = load("cubicle");
  const OptimiserReport r = run(g, Initialisation::chordal);
  EXPECT_EQ(r.projected_information, 5021);  // the MANIFEST's count of indefinite matrices
  EXPECT_NEAR(r.final_chi2, 2.75e3, 0.01 * 2.75e3);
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
