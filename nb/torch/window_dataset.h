// Training samples: windows of N left frames (consecutive, or every s-th) plus
// the right image of the window's first frame, from KITTI-layout sequences, resized, intrinsics rescaled.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "nb/data/kitti_sequence.h"

namespace nb {

struct ColourJitter {
  double brightness = 0.2, contrast = 0.2, saturation = 0.2, hue = 0.05;  // max relative change (hue: turns)
};

struct WindowDatasetOptions {
  std::string root;                    // folder holding sequences/ (and poses/)
  std::vector<std::string> sequences;  // e.g. {"00", "01"}
  int width = 416, height = 128;       // network input size
  int window = 3;                      // N
  int left_camera = 2, right_camera = 3;
  // Frame strides: every window is listed once per stride s (frames t, t + s, ...), so the nets see
  // motions s times as long; {1} is the paper's consecutive frames.
  std::vector<int> strides = {1};
};

struct WindowSample {
  torch::Tensor frames;        // [N, 3, H, W] float RGB in [0, 1]
  torch::Tensor right;         // [3, H, W]
  torch::Tensor K;             // [3, 3] at (H, W)
  torch::Tensor T_right_left;  // [4, 4] points of the left camera into the right camera
};

class WindowDataset {
 public:
  // Lists every window whose N left frames and first right frame exist. Bad root/sequence: nb::Error.
  explicit WindowDataset(const WindowDatasetOptions& options);
  size_t size() const { return windows_.size(); }
  const WindowDatasetOptions& options() const { return options_; }
  // Window `index` (0..size-1); loads and resizes the images (thread-safe).
  WindowSample get(size_t index) const;
  // The sequence of window `index`, and its frames in the window's order (the first one has the right image).
  const KittiSequence& sequence_of(size_t index) const { return *sequences_[windows_.at(index).sequence]; }
  std::vector<size_t> frames_of(size_t index) const { return frames_of(windows_.at(index)); }
  size_t first_frame(size_t index) const { return frames_of(index).front(); }

 private:
  struct Window {
    size_t sequence, start;  // start: the earliest frame in time
    int stride;
  };
  std::vector<size_t> frames_of(const Window& w) const;
  WindowDatasetOptions options_;
  std::vector<std::unique_ptr<KittiSequence>> sequences_;
  std::vector<Window> windows_;
};

// The window seen in a mirror (x -> -x in every camera): images flipped left-right, cx -> W-1-cx, and the
// right camera on the other side (T_right_left's x negated). Turns change direction, so random flips
// balance left and right turns without ground truth (Monodepth's flip augmentation).
WindowSample mirrored(const WindowSample& sample);

// Intrinsics as a [3, 3] float tensor.
torch::Tensor intrinsics_tensor(const Eigen::Matrix3d& K);

// BGR 8-bit image -> [3, H, W] float RGB in [0, 1].
torch::Tensor image_to_tensor(const cv::Mat& bgr);
// Frames 0..n-1 of `camera` resized to (width, height), each as image_to_tensor gives it (the nets'
// inputs for a whole sequence); with `progress` a progress bar on stderr.
std::vector<torch::Tensor> sequence_tensors(const KittiSequence& seq, int camera, size_t n, int width, int height,
                                            bool progress = false);
// Random brightness, contrast, saturation and hue change drawn from `seed`, the same for every image of
// one window ([..., 3, H, W] in [0, 1]), clamped to [0, 1].
torch::Tensor colour_jitter(const torch::Tensor& images, const ColourJitter& jitter, uint64_t seed);

}  // namespace nb
