// Pose net: a window of N frames stacked on channels predicts the windowed pose graph, a relative motion
// for every ordered pair (i, j), i != j.
//
// Edge order: e = 0.. N(N-1)-1 runs over i = 0..N-1, then j = 0..N-1 skipping j == i (for N = 3:
// 01, 02, 10, 12, 20, 21); see pose_edges(). Each edge is 6 numbers (tx, ty, tz, rx, ry, rz), Euler angles
// as nb/geometry/euler.h, and T_ij = [R | t] takes points of view i into view j:
//   X_j = T_ij X_i,   p_j ~ K T_ij D_i K^-1 p_i.
// In the project's frame naming T_ij is T_j_i (camera j from camera i).
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>

#include <utility>
#include <vector>

namespace nb {

// The ordered pairs (i, j) of a window of n frames, in the net's output order.
std::vector<std::pair<int, int>> pose_edges(int n);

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
