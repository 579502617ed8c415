// Validation of a training run on held-out sequences: pose-net odometry (the chained edge (1, 0),
// T_t_{t+1}, of consecutive windows) scored with the KITTI metrics, against zero-motion and constant-velocity
// baselines, plus depth error where ground-truth depth (depth_<cam>/, 16-bit PNG, metres x 256) exists.
#pragma once
#include <c10/core/Device.h>

#include <string>
#include <vector>

#include "nb/data/kitti_sequence.h"
#include "nb/eval/motion_probe.h"
#include "nb/eval/odometry_metrics.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/refine/pose_refinement.h"

namespace nb {

struct ValidationInput {
  int width = 416, height = 128, window = 3, left_camera = 2;
  int max_frames = 0;     // 0 = all frames
  int depth_frames = 20;  // frames spread over the sequence for the depth error (0 = off)
  c10::Device device = c10::Device(c10::kCPU);
  PoseRefinementOptions refine;  // off: the pose net's own edges
  WindowLossOptions loss;        // the photometric term the refinement minimises
};

// Before training: the sequence has ground truth and every frame validation will read (its first max_frames,
// the left camera) exists; nb::Error naming the file otherwise, so that no run fails after its steps.
void check_validation_sequence(const KittiSequence& seq, const ValidationInput& in);

struct DepthErrors {
  size_t frames = 0;
  double abs_rel = 0, rmse = 0, a1 = 0;  // a1: fraction with max(d/gt, gt/d) < 1.25
  double median_ratio = 0;               // median of gt / prediction (1 = metric scale)
};

struct SequenceValidation {
  std::string sequence;
  bool refined = false;                            // the pose net's edges refined (ValidationInput::refine)
  OdometryMetrics none, seven_dof;                 // no alignment (metric), and 7-DoF aligned
  OdometryMetrics zero_motion, constant_velocity;  // baselines, no alignment
  DepthErrors depth;
  MotionProbe motion;            // predicted vs true forward motion and yaw per frame
  std::vector<Pose> trajectory;  // the pose net's T_world_cam, first frame = identity
};

// The training module's nets as the pose function nb_infer runs from their export: the pose net, refined
// (`refine`, the photometric form of `loss`) under the depth net's depth with the sequence's intrinsics at
// (width, height). The caller puts the nets in eval mode.
PoseFunction nets_pose_function(DepthNet& depth, PoseNet& pose, const KittiSequence& seq, int camera, int width,
                                int height, const WindowLossOptions& loss, const PoseRefinementOptions& refine);

// Trajectory T_world_cam (first frame = identity) from the pose net over frames 0..n-1, n = frames scored;
// with in.refine on, its edges refined under the depth net's depth first.
std::vector<Pose> pose_net_trajectory(DepthNet& depth, PoseNet& pose, const KittiSequence& seq,
                                      const ValidationInput& in);
// Every frame at rest (identity).
std::vector<Pose> zero_motion_trajectory(size_t frames);
// Every step the mean ground-truth motion of the sequence (se(3) mean): knows the true average speed.
std::vector<Pose> constant_velocity_trajectory(const std::vector<Pose>& gt);
DepthErrors depth_errors(DepthNet& depth, const KittiSequence& seq, const ValidationInput& in);
// Scores one sequence (needs ground-truth poses: nb::Error otherwise). Sets the nets to eval mode and back.
SequenceValidation validate_sequence(DepthNet& depth, PoseNet& pose, const KittiSequence& seq,
                                     const ValidationInput& in);

}  // namespace nb
