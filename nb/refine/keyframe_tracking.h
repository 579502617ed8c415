// Key-frame tracking for the direct refinement (as SVO and DSO track): the depth net runs on the key-frames only
// (every k-th frame, or where the motion since the last one passes a distance or an angle), and every frame is
// aligned once, to its key-frame under that depth. The window refinement (refine_window_edges) aligns 4 pairs a
// frame and runs the depth net on every frame.
#pragma once
#include <c10/core/Device.h>
#include <torch/types.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "nb/geometry/window_edges.h"
#include "nb/models/pose_windows.h"
#include "nb/refine/pose_refinement.h"

namespace nb {

struct KeyframeTrackingOptions {
  int every = 4;  // a key-frame every this many frames (frame 0 the first), unless the motion rule is on
  // The motion rule (on where either is > 0): a frame becomes a key-frame where the pose net's motion since the
  // last key-frame passes `distance_m` or `angle_deg` (a stop makes none, a turn several).
  double distance_m = 0, angle_deg = 0;
  int pixels = 1500;  // alignment pixels per level (the window refinement's 3000: as accurate at half the time)
  bool motion_rule() const { return distance_m > 0 || angle_deg > 0; }
  bool on() const { return every > 0 || motion_rule(); }  // off (every 0, no motion rule): the window refinement
  std::string describe() const;                           // "every 4 frames" or "at 3 m or 5 deg of motion"
};

// The key-frame of frame j > 0 when every `every`-th frame from 0 is one: the last key-frame before j (a
// key-frame's own is the one before it).
inline int keyframe_of(int j, int every) { return (j - 1) / every * every; }

// The key-frames among frames 0..n-1, frame 0 first, ascending, by the options' rule; steps[j] = T_j_{j-1}
// (steps[0] unused), the motion the motion rule measures. The last frame is never one: nothing aligns to it.
std::vector<int> choose_keyframes(const std::vector<Pose>& steps, const KeyframeTrackingOptions& tracking);

// The pose net's window edges (predict_window_edges' output) -> one edge per frame j > 0, from its key-frame
// (the last of choose_keyframes before j) to j, refined by direct alignment under the key-frame's depth
// (WindowEdge::window = the key-frame). Frame j starts at the net's edge (j-1, j) composed with frame j-1's refined
// pose in the key-frame (identity when j-1 is the key-frame). The key-frames' segments are aligned in parallel, in
// chunks of 16 key-frames (one depth-net batch), each segment's frames in order. images: per frame [3, H, W] in [0, 1];
// K at (W, H); `alignment`'s max_pixels is replaced by tracking.pixels.
std::vector<WindowEdge> track_keyframes(const std::vector<WindowEdge>& net_edges,
                                        const std::vector<torch::Tensor>& images, const DepthFunction& depth,
                                        const Eigen::Matrix3d& K, const DirectAlignmentOptions& alignment,
                                        const KeyframeTrackingOptions& tracking, const c10::Device& device,
                                        RefinementTiming* timing = nullptr);

}  // namespace nb
