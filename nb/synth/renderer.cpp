#include "nb/synth/renderer.h"

#include <algorithm>
#include <cmath>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"
#include "nb/synth/texture.h"

namespace nb::synth {
namespace {

using Eigen::Vector3f;

// One ray: what it hit (box -2 for the sky) and, once shaded, its colour.
struct Probe {
  Hit hit;
  Vector3f d;
  // Which face was hit: equal keys mean one continuous, prefiltered texture.
  int32_t surface() const { return (hit.box + 2) * 8 + (hit.box == -2 ? 0 : hit.axis * 2 + (hit.sign > 0)); }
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
  void cast(float x, float y, Probe& p) const {
    const Vector3f d_cam((x - static_cast<float>(cam_.cx)) * inv_fx_,
                         (y - static_cast<float>(cam_.cy)) / static_cast<float>(cam_.fy), 1);
    p.d = R_ * d_cam;
    if (!world_.intersect(o_, p.d, settings_.max_distance / p.d.norm(), p.hit, moving_)) p.hit.box = -2;
  }

  Vector3f colour(const Probe& p) const {
    if (p.hit.box == -2) return sky(p.d, world_.seed());
    // Footprint on the surface: 1.5 pixels (a mild optical blur: sharp edges resampled by a warp
    // otherwise dominate its photometric error) at that depth, stretched on slanted surfaces by half
    // the anisotropy (a compromise between blur along and aliasing across the slant).
    const float cos_angle = std::abs(p.d[p.hit.axis]) / p.d.norm();
    const float fp = 1.5f * p.hit.t * pixel_ / std::sqrt(std::max(cos_angle, 0.02f));
    return shade(world_, p.hit, fp, moving_);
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
  // Pass 1: one ray through each pixel centre, shaded with textures prefiltered to the pixel footprint.
  // Pass 2 (antialiasing): pixels whose 8 neighbours do not all see the same face lie on a geometric
  // edge; they get 4 more rays at their corners, blended with quincunx weights (centre 1/2, corners 1/8).
  std::vector<Vector3f> colour(static_cast<size_t>(W) * H);
  std::vector<int32_t> surface(static_cast<size_t>(W) * H);
  parallel_for(
      static_cast<size_t>(H),
      [&](size_t row) {
        const int r = static_cast<int>(row);
        Probe p;
        float* z = depth ? depth->ptr<float>(r) : nullptr;
        for (int c = 0; c < W; ++c) {
          caster.cast(static_cast<float>(c), static_cast<float>(r), p);
          const size_t k = static_cast<size_t>(r) * W + c;
          colour[k] = caster.colour(p);
          surface[k] = p.surface();
          if (z) z[c] = p.hit.box == -2 ? 0.0f : p.hit.t;
        }
      },
      settings.threads);
  // Pass 2 by bands of rows, each with its own cache of corner colours (a corner serves up to 4 pixels).
  constexpr int kBand = 16;
  parallel_for(
      static_cast<size_t>((H + kBand - 1) / kBand),
      [&](size_t band) {
        std::vector<Vector3f> corner(static_cast<size_t>(kBand + 1) * (W + 1));
        std::vector<uint8_t> cached(corner.size());
        Probe p;
        const int r0 = kBand * static_cast<int>(band);
        for (int r = r0; r < std::min(H, r0 + kBand); ++r) {
          uint8_t* out = bgr.ptr<uint8_t>(r);
          for (int c = 0; c < W; ++c) {
            const size_t k = static_cast<size_t>(r) * W + c;
            Vector3f v = colour[k];
            bool edge = false;
            for (int dr = -1; dr <= 1 && !edge; ++dr)
              for (int dc = -1; dc <= 1 && !edge; ++dc) {
                const int rr = std::clamp(r + dr, 0, H - 1), cc = std::clamp(c + dc, 0, W - 1);
                edge = surface[static_cast<size_t>(rr) * W + cc] != surface[k];
              }
            if (edge && settings.antialias) {
              v *= 0.5f;
              for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                  const size_t q = static_cast<size_t>(r - r0 + dy) * (W + 1) + c + dx;
                  if (!cached[q]) {
                    caster.cast(c + dx - 0.5f, r + dy - 0.5f, p);
                    corner[q] = caster.colour(p);
                    cached[q] = 1;
                  }
                  v += 0.125f * corner[q];
                }
            }
            out[3 * c + 0] = to_byte(v.z());
            out[3 * c + 1] = to_byte(v.y());
            out[3 * c + 2] = to_byte(v.x());
          }
        }
      },
      settings.threads);
}

}  // namespace nb::synth
