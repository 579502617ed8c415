#include "nb/torch/window_dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include <opencv2/imgproc.hpp>

#include "nb/app/progress_bar.h"
#include "nb/base/error.h"
#include "nb/data/frame_cache.h"

namespace nb {

WindowDataset::WindowDataset(const WindowDatasetOptions& options) : options_(options) {
  if (options.window < 2) fail("window must be >= 2 frames, got ", options.window);
  if (options.width % 32 != 0 || options.height % 32 != 0)
    fail("image size must be a multiple of 32, got ", options.width, "x", options.height);
  if (options.strides.empty()) fail("window strides: none given");
  for (int s : options.strides)
    if (s < 1) fail("window stride must be >= 1, got ", s);
  check_frame_cache_size(options.root, options.width, options.height);
  for (const auto& name : options.sequences) {
    auto seq = std::make_unique<KittiSequence>(options.root, name);
    const auto left = seq->available_frames(options.left_camera);
    const auto right = seq->available_frames(options.right_camera);
    const std::set<size_t> have(left.begin(), left.end()), have_right(right.begin(), right.end());
    for (int stride : options.strides)
      for (size_t t : left) {
        const Window w{sequences_.size(), t, stride};
        const auto frames = frames_of(w);
        bool ok = have_right.count(frames.front()) > 0;
        for (size_t f : frames) ok = ok && have.count(f) > 0;
        if (ok) windows_.push_back(w);
      }
    sequences_.push_back(std::move(seq));
  }
  if (windows_.empty()) fail("no window of ", options.window, " frames found in ", options.root, " sequences");
}

std::vector<size_t> WindowDataset::frames_of(const Window& w) const {
  std::vector<size_t> frames;
  for (int k = 0; k < options_.window; ++k) frames.push_back(w.start + static_cast<size_t>(k * w.stride));
  return frames;
}

torch::Tensor image_to_tensor(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const auto t = torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8);
  return t.permute({2, 0, 1}).to(torch::kFloat32).div(255.0).contiguous();
}

std::vector<torch::Tensor> sequence_tensors(const KittiSequence& seq, int camera, size_t n, int width, int height,
                                            bool progress) {
  std::vector<torch::Tensor> frames(n);
  ProgressBar bar("frames", static_cast<long long>(n), 0, progress);
  for (size_t t = 0; t < n; ++t) {
    frames[t] = image_to_tensor(seq.image(camera, t, true, width, height));
    bar.update(static_cast<long long>(t + 1));
  }
  bar.finish();
  return frames;
}

torch::Tensor intrinsics_tensor(const Eigen::Matrix3d& K) {
  auto t = torch::empty({3, 3}, torch::kFloat32);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) t[r][c] = static_cast<float>(K(r, c));
  return t;
}

WindowSample WindowDataset::get(size_t index) const {
  const auto& seq = sequence_of(index);
  const auto order = frames_of(index);
  const int w = options_.width, h = options_.height;
  std::vector<torch::Tensor> frames;
  for (size_t f : order) frames.push_back(image_to_tensor(seq.image(options_.left_camera, f, true, w, h)));
  WindowSample s;
  s.frames = torch::stack(frames, 0);
  s.right = image_to_tensor(seq.image(options_.right_camera, order.front(), true, w, h));
  s.K = intrinsics_tensor(seq.camera(options_.left_camera, w, h).K());
  // X_i = X_0 + t_i (t_i: camera 0 origin in camera i), so X_right = X_left + t_right - t_left.
  const Eigen::Vector3d d = seq.calib().offset(options_.right_camera) - seq.calib().offset(options_.left_camera);
  s.T_right_left = torch::eye(4, torch::kFloat32);
  for (int r = 0; r < 3; ++r) s.T_right_left[r][3] = static_cast<float>(d(r));
  return s;
}

WindowSample mirrored(const WindowSample& sample) {
  WindowSample m;
  m.frames = sample.frames.flip({-1});
  m.right = sample.right.flip({-1});
  m.K = sample.K.clone();
  m.K[0][2] = static_cast<double>(sample.frames.size(-1) - 1) - sample.K[0][2].item<double>();
  m.T_right_left = sample.T_right_left.clone();
  m.T_right_left[0][3] = -sample.T_right_left[0][3].item<double>();
  return m;
}

torch::Tensor colour_jitter(const torch::Tensor& images, const ColourJitter& j, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto uniform = [&](double r) { return std::uniform_real_distribution<double>(-r, r)(rng); };
  const double brightness = 1 + uniform(j.brightness), contrast = 1 + uniform(j.contrast),
               saturation = 1 + uniform(j.saturation), hue = uniform(j.hue) * 2 * M_PI;
  const int64_t c = images.dim() - 3;  // channel dimension
  auto x = images * brightness;
  const auto grey = (0.299 * x.select(c, 0) + 0.587 * x.select(c, 1) + 0.114 * x.select(c, 2)).unsqueeze(c);
  const auto mean = grey.mean({c, c + 1, c + 2}, true);
  x = (x - mean) * contrast + mean;
  x = (x - grey) * saturation + grey;
  // Hue: rotate the chroma plane of YIQ.
  const double ch = std::cos(hue), sh = std::sin(hue);
  const auto R = x.select(c, 0), G = x.select(c, 1), Bc = x.select(c, 2);
  const auto Y = 0.299 * R + 0.587 * G + 0.114 * Bc;
  const auto I = 0.596 * R - 0.274 * G - 0.322 * Bc;
  const auto Q = 0.211 * R - 0.523 * G + 0.312 * Bc;
  const auto I2 = ch * I - sh * Q, Q2 = sh * I + ch * Q;
  x = torch::stack({Y + 0.956 * I2 + 0.621 * Q2, Y - 0.272 * I2 - 0.647 * Q2, Y - 1.106 * I2 + 1.703 * Q2}, c);
  return x.clamp(0, 1);
}

}  // namespace nb
