// Loop closing for the front-end: the bag-of-words loop detector over the left images, with the depth
// net's metric depth so the geometric check (PnP) gives metric loop constraints for the pose graph.
#pragma once
#include <c10/core/Device.h>

#include <vector>

#include "backend/place_recognition/loop_detector.h"
#include "backend/pose_graph/pose_graph.h"
#include "infer/window_graph.h"
#include "nb/data/kitti_sequence.h"
#include "nb/models/depth_net.h"

namespace nb {

struct LoopClosingInput {
  int camera = 2;                 // left camera of the sequence
  int net_width = 416, net_height = 128;  // the depth net's input size
  size_t frames = 0;              // frames to process (0 = all)
  c10::Device device = c10::Device(c10::kCPU);
};

// Accepted loops in frame order. Only metric (PnP) loops are returned; `non_metric` counts the others.
std::vector<place::Loop> detect_loops(const KittiSequence& seq, DepthNet& depth, const place::Vocabulary& vocabulary,
                                      const place::LoopDetectorConfig& config, const LoopClosingInput& in,
                                      int* non_metric = nullptr);

// Loop edges (kind loop) from `earlier` to `later` measuring T_earlier_later.
void add_loop_edges(posegraph::PoseGraph& graph, const std::vector<place::Loop>& loops, const EdgeNoise& noise);

}  // namespace nb
