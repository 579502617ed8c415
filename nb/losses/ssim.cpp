#include "nb/losses/ssim.h"

#include <torch/nn/functional/padding.h>
#include <torch/nn/functional/pooling.h>

namespace nb {

torch::Tensor ssim(const torch::Tensor& x, const torch::Tensor& y) {
  namespace F = torch::nn::functional;
  constexpr double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03;
  const auto pad = F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReflect);
  const auto pool = [&](const torch::Tensor& t) { return F::avg_pool2d(F::pad(t, pad), F::AvgPool2dFuncOptions(3).stride(1)); };
  const auto mu_x = pool(x), mu_y = pool(y);
  const auto sigma_x = pool(x * x) - mu_x * mu_x;
  const auto sigma_y = pool(y * y) - mu_y * mu_y;
  const auto sigma_xy = pool(x * y) - mu_x * mu_y;
  const auto num = (2 * mu_x * mu_y + C1) * (2 * sigma_xy + C2);
  const auto den = (mu_x * mu_x + mu_y * mu_y + C1) * (sigma_x + sigma_y + C2);
  return num / den;
}

}  // namespace nb
