#include "nb/synth/camera_effects.h"

#include <algorithm>
#include <cmath>

#include "nb/synth/noise.h"

namespace nb::synth {

double exposure_gain(const CameraEffects& e, uint64_t seed, int frame) {
  if (e.exposure == 0) return 1;
  const float n = value_noise(static_cast<float>(frame / 100.0), 0.5f, hash(fold_seed(seed), 0xe7));
  return 1 + e.exposure * (2 * n - 1);
}

void apply_camera_effects(cv::Mat& bgr, const CameraEffects& e, uint64_t seed, int frame, int camera) {
  if (e.exposure == 0 && e.vignetting == 0 && e.noise == 0) return;
  const double gain = exposure_gain(e, seed, frame);
  const uint32_t s = hash(fold_seed(seed), 0xa1, frame, camera);
  const double cx = 0.5 * (bgr.cols - 1), cy = 0.5 * (bgr.rows - 1), r2max = cx * cx + cy * cy;
  for (int r = 0; r < bgr.rows; ++r) {
    uint8_t* p = bgr.ptr<uint8_t>(r);
    for (int c = 0; c < bgr.cols; ++c) {
      const double g = gain * (1 - e.vignetting * ((c - cx) * (c - cx) + (r - cy) * (r - cy)) / r2max);
      for (int k = 0; k < 3; ++k) {
        double value = p[3 * c + k] * g;
        if (e.noise > 0) {  // Box-Muller from two hashed uniforms
          const uint32_t h = hash(s, r, c, k);
          const double u1 = (unit(h) + 1e-7), u2 = unit(mix32(h));
          value += e.noise * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
        }
        p[3 * c + k] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  }
}

}  // namespace nb::synth
