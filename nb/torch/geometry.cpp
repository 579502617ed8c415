#include "nb/torch/geometry.h"

#include <torch/nn/functional/vision.h>

namespace nb::torch_geo {

torch::Tensor euler_to_rotation(const torch::Tensor& e) {
  const auto x = e.select(1, 0), y = e.select(1, 1), z = e.select(1, 2);
  const auto cx = x.cos(), sx = x.sin(), cy = y.cos(), sy = y.sin(), cz = z.cos(), sz = z.sin();
  // Rx Ry Rz multiplied out.
  auto row0 = torch::stack({cy * cz, -cy * sz, sy}, 1);
  auto row1 = torch::stack({cx * sz + sx * sy * cz, cx * cz - sx * sy * sz, -sx * cy}, 1);
  auto row2 = torch::stack({sx * sz - cx * sy * cz, sx * cz + cx * sy * sz, cx * cy}, 1);
  return torch::stack({row0, row1, row2}, 1);
}

torch::Tensor pose_vec_to_matrix(const torch::Tensor& v) {
  const auto R = euler_to_rotation(v.slice(1, 3, 6));
  const auto t = v.slice(1, 0, 3).unsqueeze(2);
  const auto top = torch::cat({R, t}, 2);
  auto bottom = torch::zeros({v.size(0), 1, 4}, v.options());
  bottom.select(2, 3).fill_(1.0);
  return torch::cat({top, bottom}, 1);
}

torch::Tensor inverse_rigid(const torch::Tensor& T) {
  const auto Rt = T.slice(1, 0, 3).slice(2, 0, 3).transpose(1, 2);
  const auto t = T.slice(1, 0, 3).slice(2, 3, 4);
  const auto top = torch::cat({Rt, -torch::bmm(Rt, t)}, 2);
  return torch::cat({top, T.slice(1, 3, 4)}, 1);
}

torch::Tensor backproject(const torch::Tensor& depth, const torch::Tensor& K_inv) {
  const int64_t B = depth.size(0), H = depth.size(2), W = depth.size(3);
  const auto opts = depth.options();
  const auto v = torch::arange(H, opts).view({H, 1}).expand({H, W});
  const auto u = torch::arange(W, opts).view({1, W}).expand({H, W});
  const auto pix = torch::stack({u, v, torch::ones({H, W}, opts)}, 0).view({1, 3, H * W}).expand({B, 3, H * W});
  return torch::bmm(K_inv, pix) * depth.view({B, 1, H * W});
}

torch::Tensor transform_points(const torch::Tensor& T, const torch::Tensor& points) {
  return torch::baddbmm(T.slice(1, 0, 3).slice(2, 3, 4), T.slice(1, 0, 3).slice(2, 0, 3), points);
}

Projection project(const torch::Tensor& points, const torch::Tensor& K, int64_t height, int64_t width) {
  const int64_t B = points.size(0);
  constexpr double kMinDepth = 1e-3;
  const auto cam = torch::bmm(K, points);
  const auto z = cam.select(1, 2);
  const auto zc = z.clamp_min(kMinDepth);
  const auto u = cam.select(1, 0) / zc, v = cam.select(1, 1) / zc;
  const auto gx = 2.0 * u / static_cast<double>(width - 1) - 1.0;
  const auto gy = 2.0 * v / static_cast<double>(height - 1) - 1.0;
  Projection p;
  p.grid = torch::stack({gx, gy}, 2).view({B, height, width, 2});
  // A small tolerance keeps pixels that land exactly on the border (rounding gives 1 + 1e-16).
  constexpr double kEdge = 1.0 + 1e-5;
  const auto inside = (z > kMinDepth) & (gx.abs() <= kEdge) & (gy.abs() <= kEdge);
  p.valid = inside.to(points.scalar_type()).view({B, 1, height, width}).detach();
  return p;
}

Synthesis synthesise_view(const torch::Tensor& src_image, const torch::Tensor& tgt_depth,
                          const torch::Tensor& T_src_tgt, const torch::Tensor& K, const torch::Tensor& K_inv) {
  namespace F = torch::nn::functional;
  const int64_t H = tgt_depth.size(2), W = tgt_depth.size(3);
  const auto points = transform_points(T_src_tgt, backproject(tgt_depth, K_inv));
  Projection p = project(points, K, H, W);
  Synthesis s;
  s.image = F::grid_sample(
      src_image, p.grid,
      F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kBorder).align_corners(true));
  s.valid = p.valid;
  return s;
}

}  // namespace nb::torch_geo
