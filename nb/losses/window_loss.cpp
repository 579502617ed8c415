#include "nb/losses/window_loss.h"

#include <torch/nn/functional/pooling.h>
#include <torch/nn/functional/upsampling.h>

#include "nb/losses/cycle_consistency.h"
#include "nb/losses/photometric.h"
#include "nb/losses/smoothness.h"
#include "nb/models/depth_net.h"
#include "nb/geometry/window_edges.h"
#include "nb/torch/geometry.h"

namespace nb {
namespace F = torch::nn::functional;

namespace {

// The batch seen at 1/factor of its size: images box-filtered, intrinsics scaled as PinholeCamera::resized.
WindowBatch downsampled(const WindowBatch& batch, int64_t factor) {
  const auto pool = [&](const torch::Tensor& x) {
    auto shape = x.sizes().vec();
    const int64_t H = shape[shape.size() - 2], W = shape[shape.size() - 1];
    shape[shape.size() - 2] = H / factor;
    shape[shape.size() - 1] = W / factor;
    return F::avg_pool2d(x.reshape({-1, 3, H, W}), F::AvgPool2dFuncOptions(factor).stride(factor)).view(shape);
  };
  WindowBatch out = batch;
  out.frames = pool(batch.frames);
  out.right = pool(batch.right);
  out.K = batch.K.clone();
  out.K.narrow(1, 0, 2).div_(static_cast<double>(factor));
  out.K_inv = torch::linalg_inv(out.K);
  return out;
}

}  // namespace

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
    const WindowBatch level = pyramid ? downsampled(batch, H / Hs) : batch;
    const auto &frames_s = level.frames, &right_s = level.right, &K_s = level.K, &K_inv_s = level.K_inv;
    const auto frame = [&](int64_t i) { return frames_s.select(1, i); };
    const auto disp = (pyramid || (disp_s.size(2) == H && disp_s.size(3) == W))
                          ? disp_s
                          : F::interpolate(disp_s, F::InterpolateFuncOptions()
                                                       .size(std::vector<int64_t>{H, W})
                                                       .mode(torch::kBilinear)
                                                       .align_corners(false));
    const auto depth = disp_to_depth(disp, o.min_depth, o.max_depth).view({B, N, 1, Hs, Ws});
    if (o.temporal > 0 && o.temporal_level == 0) {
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
  if (o.temporal > 0 && o.temporal_level > 0) {
    // Only the temporal term, on the coarse level (stereo, smoothness and cycle stay at the input size).
    WindowLossOptions coarse = o;
    coarse.temporal_level = 0;
    coarse.stereo = coarse.cycle = coarse.smoothness = 0;
    coarse.full_resolution = true;  // the disparities are resized to the level
    temporal = window_loss(downsampled(batch, int64_t{1} << o.temporal_level), disps, poses, coarse).total / o.temporal;
  }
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
