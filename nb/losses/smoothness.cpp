#include "nb/losses/smoothness.h"

namespace nb {

torch::Tensor edge_aware_smoothness(const torch::Tensor& disp, const torch::Tensor& image) {
  // Normalising by the mean keeps the loss from simply shrinking the disparity.
  const auto d = disp / (disp.mean({2, 3}, true) + 1e-7);
  const int64_t H = d.size(2), W = d.size(3);
  const auto dx = (d.narrow(3, 0, W - 1) - d.narrow(3, 1, W - 1)).abs();
  const auto dy = (d.narrow(2, 0, H - 1) - d.narrow(2, 1, H - 1)).abs();
  const auto ix = (image.narrow(3, 0, W - 1) - image.narrow(3, 1, W - 1)).abs().mean(1, true);
  const auto iy = (image.narrow(2, 0, H - 1) - image.narrow(2, 1, H - 1)).abs().mean(1, true);
  return (dx * torch::exp(-ix)).mean() + (dy * torch::exp(-iy)).mean();
}

}  // namespace nb
