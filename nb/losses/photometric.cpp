#include "nb/losses/photometric.h"

#include "nb/losses/ssim.h"

namespace nb {

torch::Tensor photometric_error(const torch::Tensor& pred, const torch::Tensor& target, double ssim_weight) {
  const auto l1 = (pred - target).abs().mean(1, true);
  if (ssim_weight == 0) return l1;
  const auto dssim = ((1 - ssim(pred, target)) / 2).clamp(0, 1).mean(1, true);
  return ssim_weight * dssim + (1 - ssim_weight) * l1;
}

torch::Tensor masked_mean(const torch::Tensor& error, const torch::Tensor& mask) {
  return (error * mask).sum() / mask.sum().clamp_min(1.0);
}

}  // namespace nb
