#include "nb/models/pose_windows.h"

#include <torch/torch.h>

#include "nb/base/error.h"
#include "nb/torch/geometry.h"

namespace nb {

Pose tensor_to_pose(const torch::Tensor& T) {
  const auto c = T.to(torch::kCPU, torch::kFloat64).contiguous();
  const double* p = c.data_ptr<double>();
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) M(r, k) = p[r * 4 + k];
  return se3::from_matrix(M);
}

std::vector<std::vector<int>> consecutive_windows(int n, int N, int stride) {
  if (n < N) fail(n, " frames are fewer than one window of ", N);
  if (stride < 1 || stride > N - 1) fail("window stride ", stride, " (1 to N - 1 = ", N - 1, ")");
  std::vector<int> starts;
  for (int t = 0; t + N <= n; t += stride) starts.push_back(t);
  if (starts.back() != n - N) starts.push_back(n - N);
  std::vector<std::vector<int>> windows;
  for (const int t : starts) {
    windows.emplace_back();
    for (int k = 0; k < N; ++k) windows.back().push_back(t + k);
  }
  return windows;
}

std::vector<WindowEdge> predict_window_edges(const PoseFunction& net, const std::vector<std::vector<int>>& windows,
                                             const std::vector<torch::Tensor>& images, const c10::Device& device,
                                             int batch) {
  torch::NoGradGuard no_grad;
  std::vector<WindowEdge> edges;
  for (size_t w0 = 0; w0 < windows.size(); w0 += static_cast<size_t>(batch)) {
    const size_t w1 = std::min(windows.size(), w0 + static_cast<size_t>(batch));
    std::vector<torch::Tensor> stacked;
    for (size_t w = w0; w < w1; ++w) {
      std::vector<torch::Tensor> views;
      for (const int t : windows[w]) {
        if (t < 0 || static_cast<size_t>(t) >= images.size())
          fail("window frame ", t, " is outside the ", images.size(), " frames");
        views.push_back(images[static_cast<size_t>(t)]);
      }
      stacked.push_back(torch::cat(views, 0));
    }
    const auto out = net(torch::stack(stacked).to(device));  // [b, E, 6]
    const auto T = torch_geo::pose_vec_to_matrix(out.reshape({-1, 6})).to(torch::kCPU, torch::kFloat64);
    for (size_t w = w0; w < w1; ++w) {
      const auto pairs = pose_edges(static_cast<int>(windows[w].size()));
      if (out.size(1) != static_cast<int64_t>(pairs.size()))
        fail("pose net gives ", out.size(1), " edges per window; a window of ", windows[w].size(), " needs ",
             pairs.size());
      for (size_t e = 0; e < pairs.size(); ++e)
        edges.push_back({windows[w].front(), windows[w][static_cast<size_t>(pairs[e].first)],
                         windows[w][static_cast<size_t>(pairs[e].second)],
                         tensor_to_pose(T[static_cast<int64_t>((w - w0) * pairs.size() + e)])});
    }
  }
  return edges;
}

}  // namespace nb
