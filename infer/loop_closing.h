// Loop closing for the front-end: the bag-of-words loop detector over the left images (temporal and
// geometric checks), and the loop edges it gives the pose graph: from the crossed windows (the paper),
// from PnP on the depth net's metric depth, both, or the crossed windows aligned from the PnP pose.
#pragma once
#include <c10/core/Device.h>

#include <string>
#include <vector>

#include "backend/place_recognition/loop_detector.h"
#include "backend/pose_graph/pose_graph.h"
#include "infer/depth_map.h"
#include "nb/data/kitti_sequence.h"

namespace nb {

// refined: the crossed windows' joining edges started from the PnP pose and the odometry, then aligned
// directly (nb/refine/pose_refinement.h) as the odometry's edges are.
enum class LoopEdgeSource { crossed, pnp, both, refined };
LoopEdgeSource parse_loop_edge_source(const std::string& name);  // crossed | pnp | both | refined

struct LoopClosingInput {
  int camera = 2;                         // left camera of the sequence
  int net_width = 416, net_height = 128;  // the depth net's input size
  size_t frames = 0;                      // frames to process (0 = all)
  c10::Device device = c10::Device(c10::kCPU);
  bool progress = false;  // a progress bar with frames/s on stderr
};

struct LoopDetection {
  std::vector<place::Loop> loops;  // accepted, in frame order
  int non_metric = 0;              // accepted by the check but without metric pose (left out when PnP is needed)
  int depth_frames = 0;            // frames the depth net ran on
};

// With `depth` (not null) the geometric check is PnP on the depth net's depth of the earlier frame,
// computed only for the frames that reach the check, and only metric loops are kept; without it the check
// is the essential matrix (the crossed windows need no depth).
LoopDetection detect_loops(const KittiSequence& seq, const DepthFunction* depth, const place::Vocabulary& vocabulary,
                           const place::LoopDetectorConfig& config, const LoopClosingInput& in);

// The PnP loop edge (kind loop) from `earlier` to `later` measuring T_earlier_later.
posegraph::Edge pnp_loop_edge(const place::Loop& loop, const Mat6& information);

}  // namespace nb
