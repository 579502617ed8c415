#include "backend/pose_graph/keyframe_graph.h"

#include <algorithm>
#include <set>

#include "nb/base/error.h"
#include "nb/geometry/se3.h"

namespace nb {

int KeyframeGraph::keyframe(int frame) const {
  const auto it = leaves.find(frame);
  if (it != leaves.end()) return it->second.first;
  if (!graph.nodes.count(frame)) fail("key-frame graph: frame ", frame, " is not in the graph");
  return frame;
}

KeyframeGraph keyframe_graph(const posegraph::PoseGraph& tracking, int every) {
  tracking.validate();
  if (every < 1) fail("key-frame graph: every ", every, "-th key-frame (at least 1)");
  std::set<int> keyframes{tracking.nodes.begin()->first};
  std::map<int, const posegraph::Edge*> into;
  for (const posegraph::Edge& e : tracking.edges) {
    if (e.kind != posegraph::EdgeKind::local || e.from >= e.to || !into.emplace(e.to, &e).second)
      fail("key-frame graph: edge ", e.from, " -> ", e.to, " is not the one local edge into ", e.to,
           " from an earlier frame");
    keyframes.insert(e.from);
  }
  std::set<int> nodes;  // the first key-frame and every `every`-th after it
  int k = 0;
  for (const int kf : keyframes)
    if (k++ % every == 0) nodes.insert(kf);
  for (const int id : tracking.fixed)
    if (!nodes.count(id)) fail("key-frame graph: fixed node ", id, " is not a key-frame of the graph");
  KeyframeGraph g;
  // Every other frame from the graph node its chain of edges starts at: T_node_frame and (for the chain's next
  // links) its covariance; an edge between two nodes is the chain composed, Sigma_ac = Ad(T_bc^-1) Sigma_ab
  // Ad(T_bc^-1)^T + Sigma_bc for the right-hand perturbations the edge error uses.
  std::map<int, Mat6> covariance;  // of T_node_frame, for the frames off the graph
  for (const auto& [id, T] : tracking.nodes) {
    if (nodes.count(id)) g.graph.nodes[id] = T;
    if (id == tracking.nodes.begin()->first) continue;
    const auto it = into.find(id);
    if (it == into.end()) fail("key-frame graph: no edge into frame ", id);
    const posegraph::Edge& e = *it->second;
    const bool from_node = nodes.count(e.from) > 0;
    const int root = from_node ? e.from : g.leaves.at(e.from).first;
    const Pose T_root_from = from_node ? Pose::Identity() : g.leaves.at(e.from).second;
    const Mat6 Ad = se3::adjoint(e.T_from_to.inverse());
    Mat6 sigma = e.information.inverse();
    if (!from_node) sigma += Ad * covariance.at(e.from) * Ad.transpose();
    if (nodes.count(id)) {
      posegraph::Edge composed = e;
      composed.from = root;
      composed.T_from_to = T_root_from * e.T_from_to;
      if (!from_node) composed.information = sigma.inverse();
      g.graph.edges.push_back(composed);
    } else {
      g.leaves[id] = {root, T_root_from * e.T_from_to};
      if (keyframes.count(id)) covariance[id] = sigma;
    }
  }
  g.graph.fixed = tracking.fixed;
  return g;
}

std::vector<AcceptedLoop> loops_on_keyframes(const KeyframeGraph& g, const std::vector<AcceptedLoop>& loops) {
  const auto T_kf_frame = [&](int frame) {
    const auto it = g.leaves.find(frame);
    return it != g.leaves.end() ? it->second.second : Pose::Identity();
  };
  std::vector<AcceptedLoop> out;
  for (const AcceptedLoop& loop : loops) {
    const int frame = g.keyframe(loop.frame);
    if (out.empty() || out.back().frame != frame) out.push_back({frame, {}});
    for (posegraph::Edge e : loop.edges) {
      e.T_from_to = T_kf_frame(e.from) * e.T_from_to * T_kf_frame(e.to).inverse();
      e.from = g.keyframe(e.from);
      e.to = g.keyframe(e.to);
      if (e.from == e.to) continue;  // a loop within one key-frame's frames constrains nothing
      auto& edges = out.back().edges;
      const auto same = std::find_if(edges.begin(), edges.end(), [&](const posegraph::Edge& x) {
        return x.from == e.from && x.to == e.to && x.kind == e.kind;
      });
      if (same == edges.end()) {
        edges.push_back(e);
        continue;
      }
      // Two measurements of one key-frame pair: one edge, fused to first order in the tangent of the first,
      // T = T_1 exp((I_1 + I_2)^-1 I_2 log(T_1^-1 T_2)), information summed (what the two terms weighed).
      const Mat6 information = same->information + e.information;
      const Vec6 offset = information.ldlt().solve(e.information * se3::log(same->T_from_to.inverse() * e.T_from_to));
      same->T_from_to = same->T_from_to * se3::exp(offset);
      same->information = information;
    }
    if (out.back().edges.empty()) out.pop_back();
  }
  return out;
}

std::vector<Pose> poses_of_all_frames(const KeyframeGraph& g, const std::map<int, Pose>& keyframes) {
  std::map<int, Pose> all = keyframes;
  for (const auto& [frame, leaf] : g.leaves) all[frame] = keyframes.at(leaf.first) * leaf.second;
  std::vector<Pose> out;
  for (const auto& [id, T] : all) out.push_back(T);
  return out;
}

}  // namespace nb
