// One synthetic sequence before it is written: the town, the stereo rig and the route, with
// rendering of any frame of either camera. Tests use it to render extra views (right-camera depth).
#pragma once
#include <vector>

#include <opencv2/core.hpp>

#include "nb/geometry/se3.h"
#include "nb/synth/stereo_rig.h"
#include "nb/synth/synth_options.h"
#include "nb/synth/world.h"

namespace nb::synth {

class SynthScene {
 public:
  explicit SynthScene(const SynthOptions& options);

  const SynthOptions& options() const { return options_; }
  const World& world() const { return world_; }
  const StereoRig& rig() const { return rig_; }
  size_t frames() const { return T_map_left_.size(); }
  // Left camera (= KITTI camera 0 and 2) in the map frame.
  const std::vector<Pose>& T_map_left() const { return T_map_left_; }
  // KITTI poses: T_world_left with world = the first left camera (the first pose is the identity).
  std::vector<Pose> kitti_poses() const;
  // Moving objects at frame `frame` (empty unless options.moving_objects > 0).
  std::vector<Box> moving_boxes(size_t frame) const;
  // Renders camera 2 (left) or 3 (right) at `frame`, camera effects included; depth: CV_32F z or 0.
  void render(size_t frame, int camera, cv::Mat& bgr, cv::Mat* depth = nullptr, int threads = 1) const;

 private:
  SynthOptions options_;
  std::vector<Pose> T_map_left_;
  World world_;
  StereoRig rig_;
};

}  // namespace nb::synth
