#include "nb/losses/window_loss.h"

#include <torch/nn/functional/pooling.h>
#include <torch/nn/functional/upsampling.h>

#include "nb/losses/cycle_consistency.h"
#include "nb/losses/photometric.h"
#include "nb/losses/smoothness.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/torch/geometry.h"

namespace nb {
namespace F = torch::nn::functional;

WindowLoss window_loss(const WindowBatch& batch, const std::vector<torch::Tensor>& disps, const torch::Tensor& poses,
                       const WindowLossOptions& o) {
  const int64_t B = batch.frames.size(0), N = batch.frames.size(1), H = batch.frames.size(3), W = batch.frames.size(4);
  const auto edges = pose_edges(static_cast<int>(N));
  const int64_t E = static_cast<int64_t>(edges.size());
  const auto T = torch_geo::pose_vec_to_matrix(poses.reshape({B * E, 6})).view({B, E, 4, 4});
  const auto zero = torch::zeros({}, batch.frames.options());

  torch::Tensor temporal = zero, stereo = zero, smooth = zero;
  std::vector<torch::Tensor> unwarped;  // auto-masking's per-edge error of the unwarped source, per image size
  const double scales = static_cast<double>(disps.size());
  for (size_t s = 0; s < disps.size(); ++s) {
    const auto disp_s = disps[s];
    // Full resolution (Monodepth2): disparity upsampled to the input. Pyramid (SfMLearner): images and
    // intrinsics downsampled to the disparity, which widens the basin of large image motions.
    const bool pyramid = !o.full_resolution && (disp_s.size(2) != H || disp_s.size(3) != W);
    const int64_t Hs = pyramid ? disp_s.size(2) : H, Ws = pyramid ? disp_s.size(3) : W;
    const auto down = [&](const torch::Tensor& x) {
      if (!pyramid) return x;
      const int64_t f = H / Hs;
      const auto flat = x.reshape({-1, 3, H, W});
      auto shape = x.sizes().vec();
      shape[shape.size() - 2] = Hs;
      shape[shape.size() - 1] = Ws;
      return F::avg_pool2d(flat, F::AvgPool2dFuncOptions(f).stride(f)).view(shape);
    };
    const auto frames_s = down(batch.frames), right_s = down(batch.right);
    torch::Tensor K_s = batch.K, K_inv_s = batch.K_inv;
    if (pyramid) {
      K_s = batch.K.clone();
      K_s.narrow(1, 0, 2).div_(static_cast<double>(H / Hs));  // fx, cx, fy, cy scale with the image (as PinholeCamera::resized)
      K_inv_s = torch::linalg_inv(K_s);
    }
    const auto frame = [&](int64_t i) { return frames_s.select(1, i); };
    const auto disp = (pyramid || (disp_s.size(2) == H && disp_s.size(3) == W))
                          ? disp_s
                          : F::interpolate(disp_s, F::InterpolateFuncOptions()
                                                       .size(std::vector<int64_t>{H, W})
                                                       .mode(torch::kBilinear)
                                                       .align_corners(false));
    const auto depth = disp_to_depth(disp, o.min_depth, o.max_depth).view({B, N, 1, Hs, Ws});
    if (o.temporal > 0) {
      // Edge (i, j): rebuild view i from view j with D_i and T_ij.
      std::vector<std::vector<torch::Tensor>> per_target(static_cast<size_t>(N));
      if (o.automask && (unwarped.empty() || pyramid)) {
        torch::NoGradGuard no_grad;
        unwarped.clear();
        for (const auto& [i, j] : edges) unwarped.push_back(photometric_error(frame(j), frame(i), o.ssim_weight));
      }
      torch::Tensor sum = zero;
      for (int64_t e = 0; e < E; ++e) {
        const auto [i, j] = edges[e];
        const auto syn = torch_geo::synthesise_view(frame(j), depth.select(1, i), T.select(1, e), K_s, K_inv_s);
        auto pe = photometric_error(syn.image, frame(i), o.ssim_weight);
        if (o.min_reprojection || o.automask) {
          // Auto-masking: pixels where the unwarped source already matches better are static or textureless.
          if (o.automask) pe = torch::where(unwarped[static_cast<size_t>(e)] < pe, torch::full_like(pe, 1e3), pe);
          per_target[i].push_back(pe);
        } else {
          sum = sum + masked_mean(pe, syn.valid);
        }
      }
      if (o.min_reprojection || o.automask) {
        for (auto& list : per_target) {
          auto stacked = torch::cat(list, 1);
          auto best = o.min_reprojection ? std::get<0>(stacked.min(1, true)) : stacked;
          const auto keep = (best < 1e3).to(best.scalar_type()).detach();
          sum = sum + masked_mean(best, keep) * (o.min_reprojection ? static_cast<double>(N - 1) : 1.0);
        }
      }
      temporal = temporal + sum;
    }
    if (o.stereo > 0) {
      const auto syn = torch_geo::synthesise_view(right_s, depth.select(1, 0), batch.T_right_left, K_s, K_inv_s);
      stereo = stereo + masked_mean(photometric_error(syn.image, frame(0), o.ssim_weight), syn.valid);
    }
    if (o.smoothness > 0) {
      const auto images = batch.frames.view({B * N, 3, H, W});
      const auto img_s = s == 0 ? images
                                : F::avg_pool2d(images, F::AvgPool2dFuncOptions(int64_t{1} << s).stride(int64_t{1} << s));
      smooth = smooth + edge_aware_smoothness(disp_s, img_s) / static_cast<double>(int64_t{1} << s);
    }
  }
  temporal = temporal / scales;
  stereo = stereo / scales;
  smooth = smooth / scales;
  const auto cycle = o.cycle > 0 ? cycle_consistency_loss(T, static_cast<int>(N)) : zero;

  WindowLoss out;
  out.total = o.temporal * temporal + o.stereo * stereo + o.cycle * cycle + o.smoothness * smooth;
  out.terms = {{"temporal", temporal.item<double>()},
               {"stereo", stereo.item<double>()},
               {"cycle", cycle.item<double>()},
               {"smoothness", smooth.item<double>()}};
  return out;
}

}  // namespace nb
