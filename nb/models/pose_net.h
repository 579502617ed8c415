// Pose net: a window of N frames stacked on channels predicts the windowed pose graph, a relative motion
// for every ordered pair of frames (from, to), from != to, in nb::pose_edges(N) order
// (nb/geometry/window_edges.h; for N = 3: 01, 02, 10, 12, 20, 21). Each edge is 6 numbers
// (tx, ty, tz, rx, ry, rz), Euler angles as nb/geometry/euler.h, and [R | t] is T_to_from: it takes
// points of view `from` into view `to`:  X_to = T_to_from X_from,  p_to ~ K T_to_from D_from K^-1 p_from.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>

#include <vector>

namespace nb {

struct PoseNetOptions {
  int window = 3;                                                  // N
  std::vector<int64_t> widths = {16, 32, 64, 128, 256, 256, 256};  // the 7 stride-2 convolutions
  double rotation_scale = 0.01, translation_scale = 0.01;          // output scaling (small initial motions)
  // Mirror symmetry by construction: the motion is the mean of the window's prediction and the mirrored
  // prediction of the mirrored window (tx, ry, rz negated). A turn's direction must then come from the
  // images: a constant rotation (what auto-masking or one-sided data settle into) is ruled out.
  bool mirror_symmetric = false;
};

class PoseNetImpl : public torch::nn::Module {
 public:
  explicit PoseNetImpl(const PoseNetOptions& options = {});
  // frames: [B, 3N, H, W] in [0, 1], the N frames concatenated on channels -> [B, N(N-1), 6].
  torch::Tensor forward(const torch::Tensor& frames);
  const PoseNetOptions& options() const { return options_; }

 private:
  PoseNetOptions options_;
  torch::nn::Sequential body{nullptr};
};
TORCH_MODULE(PoseNet);

}  // namespace nb
