#include "backend/pose_graph/keyframe_graph.h"

#include <set>

#include "nb/base/error.h"

namespace nb {

int KeyframeGraph::keyframe(int frame) const {
  const auto it = leaves.find(frame);
  if (it != leaves.end()) return it->second.first;
  if (!graph.nodes.count(frame)) fail("key-frame graph: frame ", frame, " is not in the graph");
  return frame;
}

KeyframeGraph keyframe_graph(const posegraph::PoseGraph& tracking) {
  tracking.validate();
  std::set<int> keyframes{tracking.nodes.begin()->first};
  std::map<int, const posegraph::Edge*> into;
  for (const posegraph::Edge& e : tracking.edges) {
    if (e.kind != posegraph::EdgeKind::local || e.from >= e.to || !into.emplace(e.to, &e).second)
      fail("key-frame graph: edge ", e.from, " -> ", e.to, " is not the one local edge into ", e.to,
           " from an earlier frame");
    keyframes.insert(e.from);
  }
  KeyframeGraph g;
  for (const auto& [id, T] : tracking.nodes) {
    if (id != *keyframes.begin() && !into.count(id)) fail("key-frame graph: no edge into frame ", id);
    if (keyframes.count(id)) g.graph.nodes[id] = T;
  }
  for (const auto& [to, e] : into) {
    if (keyframes.count(to))
      g.graph.edges.push_back(*e);
    else
      g.leaves[to] = {e->from, e->T_from_to};
  }
  for (const int id : tracking.fixed)
    if (!keyframes.count(id)) fail("key-frame graph: fixed node ", id, " is not a key-frame");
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
      if (e.from != e.to) out.back().edges.push_back(e);  // a loop within one key-frame's frames constrains nothing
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
