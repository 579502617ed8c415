#include "nb/synth/synth_scene.h"

#include <algorithm>

#include "nb/base/error.h"
#include "nb/synth/camera_effects.h"
#include "nb/synth/noise.h"
#include "nb/synth/renderer.h"
#include "nb/synth/route.h"

namespace nb::synth {
namespace {

constexpr double kDrawDistance = 250;  // m; the town extends this far around the route

std::vector<Pose> route_for(const SynthOptions& o) {
  if (o.width < 8 || o.height < 8) fail("image size must be at least 8x8, got ", o.width, "x", o.height);
  RouteOptions r;
  r.kind = o.route;
  r.frames = o.frames;
  r.min_speed = o.min_speed;
  r.max_speed = o.max_speed;
  return make_route(StreetGrid(o.seed), r, o.seed);
}

World world_around(uint64_t seed, const std::vector<Pose>& route) {
  Eigen::Vector3d lo = route.front().translation(), hi = lo;
  for (const Pose& T : route) {
    lo = lo.cwiseMin(T.translation());
    hi = hi.cwiseMax(T.translation());
  }
  return World(seed, lo.x() - kDrawDistance, lo.z() - kDrawDistance, hi.x() + kDrawDistance, hi.z() + kDrawDistance);
}

}  // namespace

SynthScene::SynthScene(const SynthOptions& options)
    : options_(options),
      T_map_left_(route_for(options)),
      world_(world_around(options.seed, T_map_left_)),
      rig_(StereoRig::kitti_like(options.width, options.height)) {}

std::vector<Pose> SynthScene::kitti_poses() const { return se3::relative_to_first(T_map_left_); }

// Cars driving along the streets of the route's area in their right-hand lanes, wrapping around at
// the ends; a car that would swallow the camera is left out of that frame.
std::vector<Box> SynthScene::moving_boxes(size_t frame) const {
  std::vector<Box> boxes;
  if (options_.moving_objects <= 0) return boxes;
  const StreetGrid& streets = world_.streets();
  Eigen::Vector3d lo = T_map_left_.front().translation(), hi = lo;
  for (const Pose& T : T_map_left_) {
    lo = lo.cwiseMin(T.translation());
    hi = hi.cwiseMax(T.translation());
  }
  const uint32_t seed = hash(fold_seed(options_.seed), 0x3c);
  const double t = frame / 10.0;
  const Eigen::Vector3d camera = T_map_left_[frame].translation();
  for (int k = 0; k < options_.moving_objects; ++k) {
    const uint32_t h = hash(seed, k);
    const bool along_z = unit(hash(h, 1)) < 0.5f;
    const double a0 = (along_z ? lo.z() : lo.x()) - 60, a1 = (along_z ? hi.z() : hi.x()) + 60;
    const int s0 = along_z ? streets.nearest_x(lo.x()) : streets.nearest_z(lo.z());
    const int s1 = along_z ? streets.nearest_x(hi.x()) : streets.nearest_z(hi.z());
    const int s = s0 + static_cast<int>(hash(h, 2) % static_cast<uint32_t>(s1 - s0 + 1));
    const double centre = along_z ? streets.street_x(s) : streets.street_z(s);
    const double dir = unit(hash(h, 3)) < 0.5f ? 1 : -1;
    const double speed = uniform(hash(h, 4), 5, 12);
    const double span = a1 - a0;
    double along = uniform(hash(h, 5), 0, 1) * span + dir * speed * t;
    along = a0 + (along - span * std::floor(along / span));
    // Right of travel: for +z travel that is +x; for +x travel, -z.
    const double across = centre + (along_z ? dir : -dir) * StreetGrid::kLaneOffset;
    const double x = along_z ? across : along, z = along_z ? along : across;
    const float hw = along_z ? 0.9f : 2.2f, hl = along_z ? 2.2f : 0.9f;
    if (std::abs(camera.x() - x) < hw + 1.0 && std::abs(camera.z() - z) < hl + 1.0) continue;
    boxes.push_back({Eigen::Vector3f(static_cast<float>(x) - hw, -1.55f, static_cast<float>(z) - hl),
                     Eigen::Vector3f(static_cast<float>(x) + hw, -0.15f, static_cast<float>(z) + hl), Material::car,
                     hash(h, 6)});
  }
  return boxes;
}

void SynthScene::render(size_t frame, int camera, cv::Mat& bgr, cv::Mat* depth, int threads) const {
  if (frame >= frames()) fail("frame ", frame, " out of range (", frames(), " frames)");
  if (camera != 2 && camera != 3) fail("synthetic camera must be 2 (left) or 3 (right), got ", camera);
  const Pose T_map_cam = camera == 2 ? T_map_left_[frame] : T_map_left_[frame] * rig_.T_left_right();
  RenderSettings settings;
  settings.antialias = options_.antialias;
  settings.max_distance = static_cast<float>(kDrawDistance);
  settings.threads = threads;
  const std::vector<Box> moving = moving_boxes(frame);
  render_view(world_, rig_.camera, T_map_cam, settings, bgr, depth, moving.empty() ? nullptr : &moving);
  CameraEffects effects{options_.exposure, options_.vignetting, options_.noise};
  apply_camera_effects(bgr, effects, options_.seed, static_cast<int>(frame), camera);
}

}  // namespace nb::synth
