#include "nb/losses/cycle_consistency.h"

#include <vector>

#include "nb/geometry/window_edges.h"

namespace nb {
namespace {

// Each term's edges in the order they are applied: (i, j), (j, i) for every pair i < j, then
// (i, j), (j, k), (k, i) for every 3-cycle; edge (i, j) at its index in pose_edges(n) order.
std::vector<std::vector<int64_t>> cycles(int n) {
  const auto edge = [n](int i, int j) { return static_cast<int64_t>(pose_edge_index(i, j, n)); };
  std::vector<std::vector<int64_t>> out;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) out.push_back({edge(i, j), edge(j, i)});
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = i + 1; k < n; ++k)
        if (k != j) out.push_back({edge(i, j), edge(j, k), edge(k, i)});
  return out;
}

}  // namespace

torch::Tensor cycle_consistency_loss(const torch::Tensor& T, int n, CycleForm form) {
  const auto terms = cycles(n);
  if (terms.empty()) return torch::zeros({}, T.options());
  std::vector<torch::Tensor> products;
  for (const auto& c : terms) {
    auto product = T.select(1, c[0]);
    for (size_t k = 1; k < c.size(); ++k) product = torch::bmm(T.select(1, c[k]), product);
    products.push_back(product);
  }
  const auto P = torch::stack(products, 1).slice(2, 0, 3);  // [B, terms, 3, 4]
  const auto error = (P - torch::eye(4, T.options()).slice(0, 0, 3)).abs();
  if (form == CycleForm::paper) return error.mean();
  // Each edge's translation length, once; the small floor keeps its gradient finite at zero motion.
  const auto edge_length = (T.select(3, 3).slice(2, 0, 3).pow(2).sum(2) + 1e-6).sqrt();  // [B, E]
  std::vector<torch::Tensor> lengths;  // each term's mean over its edges, [B]
  for (const auto& c : terms) {
    auto sum = edge_length.select(1, c[0]);
    for (size_t k = 1; k < c.size(); ++k) sum = sum + edge_length.select(1, c[k]);
    lengths.push_back(sum / static_cast<double>(c.size()));
  }
  const auto rotation = error.slice(3, 0, 3).sum({2, 3});                         // [B, terms]
  const auto translation = error.select(3, 3).sum(2) / torch::stack(lengths, 1);  // [B, terms]
  return (rotation + translation).mean() / 12.0;
}

}  // namespace nb
