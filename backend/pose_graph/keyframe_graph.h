// Key-frame tracking's graph reduced to its key-frames (the scalability step the paper leaves open): a
// non-key-frame is a leaf, one edge from its key-frame, so the key-frames alone carry the optimisation. Loop
// edges move onto the key-frames through the leaves' edges; after the solve every other frame is placed from
// its key-frame. Torch-free.
#pragma once
#include <map>
#include <utility>
#include <vector>

#include "backend/pose_graph/online_backend.h"
#include "backend/pose_graph/pose_graph.h"

namespace nb {

struct KeyframeGraph {
  posegraph::PoseGraph graph;                  // the key-frames and the edges among them
  std::map<int, std::pair<int, Pose>> leaves;  // every other frame -> its key-frame and T_keyframe_frame
  int keyframe(int frame) const;               // the frame itself when it is a key-frame
};

// tracking: local edges only, one into each node but the lowest, from a lower node (nb::build_tracking_graph).
// Key-frames: the lowest node and every node an edge starts from. `every` > 1 keeps only the first and every
// every-th key-frame in the graph: the others become leaves too, and the edges between the kept ones are the
// chains of tracking edges composed, with the chain's covariance (first order) as their information.
KeyframeGraph keyframe_graph(const posegraph::PoseGraph& tracking, int every = 1);

// Loop edges between frames -> between their key-frames, T_kf(a)_kf(b) = T_kf(a)_a T_a_b T_kf(b)_b^-1 (the
// information as it was); each loop at the key-frame of its frame, loops that share one merged (in order), and
// their edges that land on one key-frame pair fused into one (first order, information summed).
std::vector<AcceptedLoop> loops_on_keyframes(const KeyframeGraph& g, const std::vector<AcceptedLoop>& loops);

// Every frame's T_world_frame in id order: the key-frames at `keyframes` (the solved graph.nodes), the
// others from their key-frame.
std::vector<Pose> poses_of_all_frames(const KeyframeGraph& g, const std::map<int, Pose>& keyframes);

}  // namespace nb
