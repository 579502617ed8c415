#include "support/windowed_graph_sim.h"

#include <cmath>
#include <random>

#include "nb/base/error.h"

namespace nb::test {
namespace {
using posegraph::Edge;
using posegraph::EdgeKind;

struct Noise {
  std::mt19937 rng;
  std::normal_distribution<double> n{0.0, 1.0};
  Pose sample(double sigma_t, double sigma_r) {
    Vec6 xi;
    for (int k = 0; k < 6; ++k) xi[k] = n(rng) * (k < 3 ? sigma_t : sigma_r);
    return se3::exp(xi);
  }
};

Mat6 isotropic_information(double sigma_t, double sigma_r) {
  Mat6 omega = Mat6::Zero();
  omega.diagonal() << Eigen::Vector3d::Constant(1.0 / (sigma_t * sigma_t)),
      Eigen::Vector3d::Constant(1.0 / (sigma_r * sigma_r));
  return omega;
}

}  // namespace

WindowedGraph make_windowed_graph(const std::vector<Pose>& gt, const WindowedGraphOptions& o) {
  const int n = static_cast<int>(gt.size());
  if (o.window < 2 || n < o.window) fail("windowed graph needs window >= 2 and at least window frames");
  WindowedGraph out;
  Noise noise{std::mt19937(o.seed)};

  // Drifting odometry: each true step with a scale and yaw bias plus noise.
  out.odometry.resize(n);
  out.odometry[0] = gt[0];
  for (int k = 1; k < n; ++k) {
    Pose step = se3::between(gt[k - 1], gt[k]);
    step.translation() *= 1.0 + o.drift_scale;
    Vec6 bias = Vec6::Zero();
    bias[4] = o.drift_yaw;
    out.odometry[k] = out.odometry[k - 1] * step * se3::exp(bias) * noise.sample(o.odom_trans_noise, o.odom_rot_noise);
  }

  // Local edges: all ordered pairs in each window. Their information combines the edge's own noise
  // with the odometry's per-step noise, which is what separates them from the truth.
  const double local_t = std::hypot(o.edge_trans_noise, o.odom_trans_noise);
  const double local_r = std::hypot(o.edge_rot_noise, o.odom_rot_noise);
  posegraph::PoseGraph& g = out.graph;
  for (int k = 0; k < n; ++k) g.nodes[k] = out.odometry[k];
  g.fixed.insert(0);
  for (int s = 0; s + o.window <= n; ++s)
    for (int a = s; a < s + o.window; ++a)
      for (int b = s; b < s + o.window; ++b) {
        if (a == b) continue;
        Edge e;
        e.from = a;
        e.to = b;
        e.T_from_to =
            se3::between(out.odometry[a], out.odometry[b]) * noise.sample(o.edge_trans_noise, o.edge_rot_noise);
        e.information = isotropic_information(local_t, local_r);
        e.kind = EdgeKind::local;
        g.edges.push_back(e);
      }
  // Chained start: compose the k -> k+1 edges. Edges come window by window, so when a later window
  // re-measures k -> k+1 it overwrites node k+1 before k+1 -> k+2 is composed: one consistent chain.
  for (const Edge& e : g.edges)
    if (e.to == e.from + 1) g.nodes[e.to] = g.nodes[e.from] * e.T_from_to;

  // True loops: the closest earlier frame at least loop_min_gap frames back, one per loop_stride.
  const Mat6 loop_info = isotropic_information(o.loop_trans_noise, o.loop_rot_noise);
  int last_loop = -o.loop_stride;
  for (int i = o.loop_min_gap; i < n; ++i) {
    if (i - last_loop < o.loop_stride) continue;
    int best = -1;
    double best_d = o.loop_radius;
    for (int j = 0; j <= i - o.loop_min_gap; ++j) {
      const double d = (gt[i].translation() - gt[j].translation()).norm();
      if (d < best_d) best_d = d, best = j;
    }
    if (best < 0) continue;
    Edge e;
    e.from = best;
    e.to = i;
    e.T_from_to = se3::between(gt[best], gt[i]) * noise.sample(o.loop_trans_noise, o.loop_rot_noise);
    e.information = loop_info;
    e.kind = EdgeKind::loop;
    out.true_loops.push_back(g.edges.size());
    g.edges.push_back(e);
    last_loop = i;
  }

  // False loops: far-apart frames (in time and space) claimed to be at nearly the same pose.
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int tries = 0; static_cast<int>(out.false_loops.size()) < o.false_loops; ++tries) {
    if (tries > 100000) fail("could not place ", o.false_loops, " false loops on this trajectory");
    int i = pick(noise.rng), j = pick(noise.rng);
    if (i < j) std::swap(i, j);
    if (i - j < o.loop_min_gap) continue;
    if ((gt[i].translation() - gt[j].translation()).norm() < o.false_loop_min_distance) continue;
    Edge e;
    e.from = j;
    e.to = i;
    e.T_from_to = noise.sample(o.loop_trans_noise, o.loop_rot_noise);
    e.information = loop_info;
    e.kind = EdgeKind::loop;
    out.false_loops.push_back(g.edges.size());
    g.edges.push_back(e);
  }
  return out;
}

}  // namespace nb::test
