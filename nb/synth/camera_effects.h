// Camera realism for synthetic images: exposure drift, vignetting and sensor noise, deterministic in
// the seed and frame (applied after rendering, before writing).
#pragma once
#include <cstdint>

#include <opencv2/core.hpp>

namespace nb::synth {

struct CameraEffects {
  double exposure = 0;    // amplitude of the slow gain drift (shared by both cameras)
  double vignetting = 0;  // relative brightness loss at the corners, falling off as r^2
  double noise = 0;       // std of Gaussian noise in 8-bit levels, independent per pixel and camera
};

// Gain of frame `frame` (1 when exposure = 0): a smooth random curve over ~10 s.
double exposure_gain(const CameraEffects& effects, uint64_t seed, int frame);
// Applies gain, vignetting and noise to a CV_8UC3 image in place; `camera` separates the noise of 2 and 3.
void apply_camera_effects(cv::Mat& bgr, const CameraEffects& effects, uint64_t seed, int frame, int camera);

}  // namespace nb::synth
