// Pose cycle consistency of a window's pose graph: composing the predicted motions around every cycle
// should give the identity. Uses the edge order and direction of nb/models/pose_net.h (X_j = T_ij X_i).
#pragma once
#include <torch/types.h>

namespace nb {

// paper: |M - I| over the top 3x4 block. Its translation column is linear in the motions' lengths, so it
// always pulls them shorter. scale_free: the column divided by the cycle's mean motion length, so a uniform
// scale of every translation leaves the term unchanged (the rotation block does not depend on it).
enum class CycleForm { paper, scale_free };

// T: [B, N(N-1), 4, 4] in pose_edges(n) order. Terms: T_ji T_ij for every pair i < j and T_ki T_jk T_ij
// for every directed 3-cycle (i, j, k) with i the smallest index (both directions). Loss = mean over
// terms, batch and the 12 entries of the top 3x4 block of |M - I| (the translation entries relative
// under scale_free). 0 for n < 2.
torch::Tensor cycle_consistency_loss(const torch::Tensor& T, int n, CycleForm form = CycleForm::paper);

}  // namespace nb
