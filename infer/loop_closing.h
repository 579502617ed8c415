// Loop closing for the front-end: the loop detector over the left images (bag of words, the depth net's
// learned descriptor or both; temporal and geometric checks), and the loop edges it gives the pose graph: from
// the crossed windows (the paper), from PnP on the depth net's metric depth, both, or the crossed windows
// aligned from the PnP pose.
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

// Which place recognition proposes the candidates: bow (ORB bag of words, the paper), learned (the depth net's
// global descriptor, nearest neighbours), both (either detector's loop at a frame; the bag of words' first).
enum class LoopSource { bow, learned, both };
LoopSource parse_loop_source(const std::string& name);  // bow | learned | both
const char* loop_source_name(LoopSource source);

// What each source needs: the vocabulary (bow, both), one global descriptor per frame (learned, both).
struct PlaceRecognition {
  LoopSource source = LoopSource::bow;
  const place::Vocabulary* vocabulary = nullptr;
  const std::vector<std::vector<float>>* descriptors = nullptr;
};

struct LoopClosingInput {
  int camera = 2;                         // left camera of the sequence
  int net_width = 416, net_height = 128;  // the depth net's input size
  size_t frames = 0;                      // frames to process (0 = all)
  c10::Device device = c10::Device(c10::kCPU);
  bool progress = false;  // a progress bar with frames/s on stderr
};

struct LoopDetection {
  std::vector<place::Loop> loops;        // accepted, in frame order
  int non_metric = 0;                    // accepted by the check but without metric pose (left out when PnP is needed)
  int depth_frames = 0;                  // frames the depth net ran on
  int bow_loops = 0, learned_loops = 0;  // usable loops of each detector (with both, a frame may count in each)
  // Seconds: reading the images, ORB, each detector's queries and checks, the depth net for the PnP checks.
  double read_s = 0, features_s = 0, bow_s = 0, learned_s = 0, check_depth_s = 0;
};

// With `depth` (not null) the geometric check is PnP on the depth net's depth of the earlier frame,
// computed only for the frames that reach the check, and only metric loops are kept; without it the check
// is the essential matrix (the crossed windows need no depth).
LoopDetection detect_loops(const KittiSequence& seq, const DepthFunction* depth, const PlaceRecognition& recognition,
                           const place::LoopDetectorConfig& config, const LoopClosingInput& in);

// The PnP loop edge (kind loop) from `earlier` to `later` measuring T_earlier_later.
posegraph::Edge pnp_loop_edge(const place::Loop& loop, const Mat6& information);

}  // namespace nb
