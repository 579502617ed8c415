#include "nb/losses/cycle_consistency.h"

#include <vector>

namespace nb {

torch::Tensor cycle_consistency_loss(const torch::Tensor& T, int n) {
  // Index of edge (i, j) in pose_edges(n) order.
  const auto edge = [n](int i, int j) { return static_cast<int64_t>(i * (n - 1) + (j < i ? j : j - 1)); };
  const auto M = [&](int i, int j) { return T.select(1, edge(i, j)); };
  std::vector<torch::Tensor> products;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) products.push_back(torch::bmm(M(j, i), M(i, j)));
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = i + 1; k < n; ++k)
        if (k != j) products.push_back(torch::bmm(M(k, i), torch::bmm(M(j, k), M(i, j))));
  if (products.empty()) return torch::zeros({}, T.options());
  const auto P = torch::stack(products, 1).slice(2, 0, 3);  // [B, terms, 3, 4]
  const auto I = torch::eye(4, T.options()).slice(0, 0, 3);
  return (P - I).abs().mean();
}

}  // namespace nb
