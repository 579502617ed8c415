#include "nb/losses/ssim.h"

#include <torch/types.h>

namespace nb {
namespace {

// Sum of three neighbours along dimension d, the borders mirrored (reflection padding by 1).
torch::Tensor sum3(const torch::Tensor& t, int64_t d) {
  const int64_t n = t.size(d);
  const auto padded = torch::cat({t.narrow(d, 1, 1), t, t.narrow(d, n - 2, 1)}, d);
  return padded.narrow(d, 0, n) + padded.narrow(d, 1, n) + padded.narrow(d, 2, n);
}

// The 3x3 mean of a reflection-padded image, as separable sums: the same values as avg_pool2d on
// F::pad(reflect) to rounding, 4x faster forward and backward on the CPU (bench_train --profile).
torch::Tensor pool(const torch::Tensor& t) { return sum3(sum3(t, 3), 2) / 9.0; }

}  // namespace

torch::Tensor ssim(const torch::Tensor& x, const torch::Tensor& y) {
  constexpr double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03;
  const auto mu_x = pool(x), mu_y = pool(y);
  const auto sigma_x = pool(x * x) - mu_x * mu_x;
  const auto sigma_y = pool(y * y) - mu_y * mu_y;
  const auto sigma_xy = pool(x * y) - mu_x * mu_y;
  const auto num = (2 * mu_x * mu_y + C1) * (2 * sigma_xy + C2);
  const auto den = (mu_x * mu_x + mu_y * mu_y + C1) * (sigma_x + sigma_y + C2);
  return num / den;
}

}  // namespace nb
