#include "nb/synth/renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "nb/app/error.h"
#include "nb/synth/texture.h"

namespace nb::synth {
namespace {

using Eigen::Vector3f;

struct Sample {
  Vector3f colour;
  float depth;  // z in the camera frame, 0 for the sky
};

class ViewCaster {
 public:
  ViewCaster(const World& world, const PinholeCamera& cam, const Pose& T_map_cam, const RenderSettings& s,
             const std::vector<Box>* moving)
      : world_(world), cam_(cam), settings_(s), moving_(moving) {
    R_ = T_map_cam.linear().cast<float>();
    o_ = T_map_cam.translation().cast<float>();
    inv_fx_ = static_cast<float>(1 / cam.fx);
    // Pixel footprint at unit depth: the geometric mean of the x and y pixel sizes.
    pixel_ = static_cast<float>(1 / std::sqrt(cam.fx * cam.fy));
  }

  // Ray through image point (x, y); its parameter t equals the depth z because d_cam.z = 1.
  Sample cast(float x, float y) const {
    const Vector3f d_cam((x - static_cast<float>(cam_.cx)) * inv_fx_, (y - static_cast<float>(cam_.cy)) / static_cast<float>(cam_.fy), 1);
    const Vector3f d = R_ * d_cam;
    Hit hit;
    if (!world_.intersect(o_, d, settings_.max_distance / d.norm(), hit, moving_)) return {sky(d, world_.seed()), 0};
    // Footprint on the surface: pixel size at that depth, stretched on slanted surfaces (half the
    // anisotropy, as a compromise between blur along and aliasing across).
    const float cos_angle = std::abs(d[hit.axis]) / d.norm();
    const float fp = hit.t * pixel_ / std::sqrt(std::max(cos_angle, 0.02f));
    return {shade(world_, hit, fp, moving_), hit.t};
  }

 private:
  const World& world_;
  const PinholeCamera& cam_;
  const RenderSettings& settings_;
  const std::vector<Box>* moving_;
  Eigen::Matrix3f R_;
  Vector3f o_;
  float inv_fx_, pixel_;
};

inline uint8_t to_byte(float v) { return static_cast<uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); }

}  // namespace

void render_view(const World& world, const PinholeCamera& camera, const Pose& T_map_cam, const RenderSettings& settings,
                 cv::Mat& bgr, cv::Mat* depth, const std::vector<Box>* moving) {
  const int W = camera.width, H = camera.height;
  if (W <= 0 || H <= 0) fail("render_view: image size must be positive, got ", W, "x", H);
  bgr.create(H, W, CV_8UC3);
  if (depth) depth->create(H, W, CV_32F);
  const ViewCaster caster(world, camera, T_map_cam, settings, moving);
  constexpr int kBand = 8;  // rows per work item
  const int bands = (H + kBand - 1) / kBand;
  std::atomic<int> next{0};
  auto work = [&]() {
    std::vector<Vector3f> upper(W + 1), lower(W + 1);
    for (int band = next++; band < bands; band = next++) {
      const int r0 = band * kBand, r1 = std::min(H, r0 + kBand);
      if (settings.antialias)
        for (int c = 0; c <= W; ++c) upper[c] = caster.cast(c - 0.5f, r0 - 0.5f).colour;
      for (int r = r0; r < r1; ++r) {
        if (settings.antialias)
          for (int c = 0; c <= W; ++c) lower[c] = caster.cast(c - 0.5f, r + 0.5f).colour;
        uint8_t* out = bgr.ptr<uint8_t>(r);
        float* z = depth ? depth->ptr<float>(r) : nullptr;
        for (int c = 0; c < W; ++c) {
          const Sample s = caster.cast(static_cast<float>(c), static_cast<float>(r));
          Vector3f colour = s.colour;
          if (settings.antialias) colour = 0.5f * colour + 0.125f * (upper[c] + upper[c + 1] + lower[c] + lower[c + 1]);
          out[3 * c + 0] = to_byte(colour.z());
          out[3 * c + 1] = to_byte(colour.y());
          out[3 * c + 2] = to_byte(colour.x());
          if (z) z[c] = s.depth;
        }
        std::swap(upper, lower);
      }
    }
  };
  const int threads = std::clamp(settings.threads, 1, bands);
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace nb::synth
