// Pose cycle consistency of a window's pose graph: composing the predicted motions around every cycle
// should give the identity. Uses the edge order and direction of nb/models/pose_net.h (X_j = T_ij X_i).
#pragma once
#include <torch/types.h>

namespace nb {

// T: [B, N(N-1), 4, 4] in pose_edges(n) order. Terms: T_ji T_ij for every pair i < j and T_ki T_jk T_ij
// for every directed 3-cycle (i, j, k) with i the smallest index (both directions). Loss = mean over
// terms, batch and the 12 entries of the top 3x4 block of |M - I|. 0 for n < 2.
torch::Tensor cycle_consistency_loss(const torch::Tensor& T, int n);

}  // namespace nb
