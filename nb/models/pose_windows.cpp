#include "nb/models/pose_windows.h"

#include <torch/torch.h>

#include "nb/app/error.h"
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

std::vector<WindowEdge> predict_window_edges(PoseNet& net, const std::vector<torch::Tensor>& frames,
                                             const c10::Device& device, int batch) {
  const int N = net->options().window;
  const int n = static_cast<int>(frames.size());
  if (n < N) fail(n, " frames are fewer than one window of ", N);
  const bool was_training = net->is_training();
  net->eval();
  torch::NoGradGuard no_grad;
  const auto pairs = pose_edges(N);
  std::vector<WindowEdge> edges;
  for (int t0 = 0; t0 + N <= n; t0 += batch) {
    std::vector<torch::Tensor> windows;
    for (int t = t0; t < std::min(t0 + batch, n - N + 1); ++t)
      windows.push_back(torch::cat(std::vector<torch::Tensor>(frames.begin() + t, frames.begin() + t + N), 0));
    const auto out = net->forward(torch::stack(windows).to(device));  // [b, E, 6]
    const auto T = torch_geo::pose_vec_to_matrix(out.reshape({-1, 6})).to(torch::kCPU, torch::kFloat64);
    for (int b = 0; b < static_cast<int>(windows.size()); ++b)
      for (size_t e = 0; e < pairs.size(); ++e)
        edges.push_back({t0 + b, t0 + b + pairs[e].first, t0 + b + pairs[e].second,
                         tensor_to_pose(T[b * static_cast<int64_t>(pairs.size()) + static_cast<int64_t>(e)])});
  }
  net->train(was_training);
  return edges;
}

std::vector<Pose> chain_window_odometry(const std::vector<WindowEdge>& edges, int window) {
  std::vector<Pose> traj{Pose::Identity()};
  const size_t per_window = static_cast<size_t>(window) * (window - 1);
  // Edge (1, 0) of each window is T_t_{t+1} (points of t+1 into t), index N - 1 in pose_edges order.
  for (size_t w = 0; w * per_window < edges.size(); ++w) traj.push_back(traj.back() * edges[w * per_window + window - 1].T_j_i);
  return traj;
}

}  // namespace nb
