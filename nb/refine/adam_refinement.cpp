#include "nb/refine/adam_refinement.h"

#include <torch/nn/functional/upsampling.h>
#include <torch/optim/adam.h>

#include "nb/base/error.h"
#include "nb/torch/geometry.h"

namespace nb {
namespace F = torch::nn::functional;

namespace {

// Depth [B, N, 1, H, W] at (h, w): its inverse resized bilinearly, as window_loss resizes the disparity
// (the inverse depth is affine in the sigmoid disparity, so the two agree).
torch::Tensor depth_resized(const torch::Tensor& depth, int64_t h, int64_t w) {
  const int64_t B = depth.size(0), N = depth.size(1), H = depth.size(3), W = depth.size(4);
  if (h == H && w == W) return depth;
  const auto inv = F::interpolate(
      depth.reshape({B * N, 1, H, W}).reciprocal(),
      F::InterpolateFuncOptions().size(std::vector<int64_t>{h, w}).mode(torch::kBilinear).align_corners(false));
  return inv.reciprocal().view({B, N, 1, h, w});
}

}  // namespace

torch::Tensor adam_refined_poses(const torch::Tensor& frames, const torch::Tensor& K, const torch::Tensor& depth,
                                 const torch::Tensor& poses, const WindowLossOptions& loss,
                                 const PoseRefinementOptions& o) {
  if (!o.enabled()) return poses.detach();
  const int64_t B = poses.size(0), E = poses.size(1);
  torch::AutoGradMode grad(true);
  WindowBatch batch;
  batch.frames = frames.detach();
  batch.K = K.detach();
  batch.K_inv = torch::linalg_inv(batch.K);
  // Adam's step is ~lr per coordinate: the variables are the poses in units of each coordinate's step.
  const auto step = torch::tensor(
      {o.translation_step, o.translation_step, o.translation_step, o.rotation_step, o.rotation_step, o.rotation_step},
      poses.options());
  const auto start = poses.detach();
  auto u = torch::zeros_like(start).requires_grad_(true);
  for (const int level : o.levels) {
    if (level < 0) fail("pose refinement level ", level, " (must be >= 0)");
    const WindowBatch at = downsampled_batch(batch, int64_t{1} << level);
    const auto d = depth_resized(depth.detach(), at.frames.size(3), at.frames.size(4));
    const auto unwarped = unwarped_errors(at, loss);
    torch::optim::Adam adam({u}, torch::optim::AdamOptions(1.0));
    for (int k = 0; k < o.iterations; ++k) {
      const double lr = 1.0 - 0.9 * k / std::max(1, o.iterations - 1);
      static_cast<torch::optim::AdamOptions&>(adam.param_groups()[0].options()).lr(lr);
      adam.zero_grad();
      const auto T = torch_geo::pose_vec_to_matrix((start + u * step).reshape({B * E, 6})).view({B, E, 4, 4});
      temporal_photometric_term(at, d, T, unwarped, loss).backward();
      adam.step();
    }
  }
  return (start + u * step).detach();
}

}  // namespace nb
