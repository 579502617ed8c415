// Differentiable, batched camera geometry on torch tensors: Euler angles, pose vectors, back-projection,
// projection and view synthesis with grid_sample. Pixel centres are at integer coordinates (u = 0..W-1),
// normalised as 2u/(W-1)-1, which is what grid_sample means by align_corners = true.
#pragma once
#include <torch/types.h>

namespace nb::torch_geo {

// e: [B, 3] = (rx, ry, rz) -> R: [B, 3, 3] = Rx(rx) Ry(ry) Rz(rz), the convention of nb/geometry/euler.h.
torch::Tensor euler_to_rotation(const torch::Tensor& e);
// v: [B, 6] = (tx, ty, tz, rx, ry, rz) -> T: [B, 4, 4] = [R(r) | t; 0 0 0 1].
torch::Tensor pose_vec_to_matrix(const torch::Tensor& v);
// Inverse of rigid transforms T: [B, 4, 4].
torch::Tensor inverse_rigid(const torch::Tensor& T);

// depth: [B, 1, H, W], K_inv: [B, 3, 3] -> camera points [B, 3, H*W] (X = d K^-1 [u v 1]^T).
torch::Tensor backproject(const torch::Tensor& depth, const torch::Tensor& K_inv);
// Points [B, 3, P] transformed by T: [B, 4, 4].
torch::Tensor transform_points(const torch::Tensor& T, const torch::Tensor& points);

struct Projection {
  torch::Tensor grid;   // [B, H, W, 2] normalised sampling coordinates for grid_sample (align_corners = true)
  torch::Tensor valid;  // [B, 1, H, W] float: 1 where the point is in front of the camera and inside the image
};
// Projects camera points [B, 3, H*W] with K: [B, 3, 3] into an image of size (H, W).
Projection project(const torch::Tensor& points, const torch::Tensor& K, int64_t height, int64_t width);

struct Synthesis {
  torch::Tensor image;  // [B, C, H, W]: the target view rebuilt from the source image
  torch::Tensor valid;  // [B, 1, H, W]
};
// View synthesis: each target pixel p_t with depth D_t is mapped by T_src_tgt (points of the target view
// into the source view): p_s ~ K T D_t K^-1 p_t, and the source image is sampled there (bilinear,
// border padding; `valid` marks pixels whose p_s lies in front of the camera and inside the image).
Synthesis synthesise_view(const torch::Tensor& src_image, const torch::Tensor& tgt_depth,
                          const torch::Tensor& T_src_tgt, const torch::Tensor& K, const torch::Tensor& K_inv);

}  // namespace nb::torch_geo
