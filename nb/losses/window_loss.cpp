#include "nb/losses/window_loss.h"

#include <torch/nn/functional/pooling.h>
#include <torch/nn/functional/upsampling.h>

#include "nb/geometry/window_edges.h"
#include "nb/losses/cycle_consistency.h"
#include "nb/losses/photometric.h"
#include "nb/losses/smoothness.h"
#include "nb/models/depth_net.h"
#include "nb/torch/geometry.h"

namespace nb {
namespace F = torch::nn::functional;

WindowBatch downsampled_batch(const WindowBatch& batch, int64_t factor) {
  if (factor == 1) return batch;
  const auto pool = [&](const torch::Tensor& x) {
    auto shape = x.sizes().vec();
    const int64_t H = shape[shape.size() - 2], W = shape[shape.size() - 1];
    shape[shape.size() - 2] = H / factor;
    shape[shape.size() - 1] = W / factor;
    return F::avg_pool2d(x.reshape({-1, 3, H, W}), F::AvgPool2dFuncOptions(factor).stride(factor)).view(shape);
  };
  WindowBatch out = batch;
  out.frames = pool(batch.frames);
  if (batch.right.defined()) out.right = pool(batch.right);
  out.K = batch.K.clone();
  out.K.narrow(1, 0, 2).div_(static_cast<double>(factor));
  out.K_inv = torch::linalg_inv(out.K);
  return out;
}

namespace {

// Depth [B, N, 1, h, w] of the frames at the size of `level`'s images, from one scale's disparities
// [B * N, 1, h', w'] (bilinear upsampling where the sizes differ).
torch::Tensor depth_at(const WindowBatch& level, const torch::Tensor& disp, const WindowLossOptions& o) {
  const int64_t B = level.frames.size(0), N = level.frames.size(1), h = level.frames.size(3), w = level.frames.size(4);
  const auto sized = disp.size(2) == h && disp.size(3) == w ? disp
                                                            : F::interpolate(disp, F::InterpolateFuncOptions()
                                                                                       .size(std::vector<int64_t>{h, w})
                                                                                       .mode(torch::kBilinear)
                                                                                       .align_corners(false));
  return disp_to_depth(sized, o.min_depth, o.max_depth).view({B, N, 1, h, w});
}

}  // namespace

std::vector<torch::Tensor> unwarped_errors(const WindowBatch& level, const WindowLossOptions& o) {
  if (!o.automask || o.temporal <= 0) return {};
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (const auto& [i, j] : pose_edges(static_cast<int>(level.frames.size(1))))
    out.push_back(photometric_error(level.frames.select(1, j), level.frames.select(1, i), o.ssim_weight));
  return out;
}

// Auto-masking (Monodepth2's) keeps per pixel the smaller of the warped and the unwarped source's error
// (`unwarped`, per edge): where the unwarped image already matches (static or textureless) the pixel adds a
// constant, so no gradient, and stays in the mean (leaving it out would reward motions that make pixels
// unusable). Minimum reprojection takes, per pixel of each target, the best of its sources. These two paths
// use every pixel, as Monodepth2 does (border padding); only the plain path drops those warped from outside.
torch::Tensor temporal_photometric_term(const WindowBatch& level, const torch::Tensor& depth, const torch::Tensor& T,
                                        const std::vector<torch::Tensor>& unwarped, const WindowLossOptions& o) {
  const int64_t N = level.frames.size(1);
  const auto edges = pose_edges(static_cast<int>(N));
  const auto frame = [&](int64_t i) { return level.frames.select(1, i); };
  torch::Tensor sum = torch::zeros({}, level.frames.options());
  if (!o.min_reprojection && !o.automask) {
    for (size_t e = 0; e < edges.size(); ++e) {
      const auto [i, j] = edges[e];
      const auto syn = torch_geo::synthesise_view(frame(j), depth.select(1, i), T.select(1, static_cast<int64_t>(e)),
                                                  level.K, level.K_inv);
      sum = sum + masked_mean(photometric_error(syn.image, frame(i), o.ssim_weight), syn.valid);
    }
    return sum;
  }
  // Per target i, the errors of its sources ([B, 1, h, w] each).
  std::vector<std::vector<torch::Tensor>> errors(static_cast<size_t>(N));
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto [i, j] = edges[e];
    const auto syn = torch_geo::synthesise_view(frame(j), depth.select(1, i), T.select(1, static_cast<int64_t>(e)),
                                                level.K, level.K_inv);
    const auto pe = photometric_error(syn.image, frame(i), o.ssim_weight);
    errors[i].push_back(o.automask ? torch::minimum(pe, unwarped[e]) : pe);
  }
  // Times the N - 1 sources: the same weight per edge as the plain path's sum of edge means.
  for (int64_t i = 0; i < N; ++i) {
    const auto error = torch::cat(errors[i], 1);  // [B, N - 1, h, w]
    sum = sum + (o.min_reprojection ? std::get<0>(error.min(1, true)) : error).mean() * static_cast<double>(N - 1);
  }
  return sum;
}

namespace {

// The stereo term: the first left frame rebuilt from its right image with D_0 (depth0: [B, 1, h, w]).
torch::Tensor stereo_term(const WindowBatch& level, const torch::Tensor& depth0, double ssim_weight) {
  const auto syn = torch_geo::synthesise_view(level.right, depth0, level.T_right_left, level.K, level.K_inv);
  return masked_mean(photometric_error(syn.image, level.frames.select(1, 0), ssim_weight), syn.valid);
}

}  // namespace

WindowLoss window_loss(const WindowBatch& batch, const std::vector<torch::Tensor>& disps, const torch::Tensor& poses,
                       const WindowLossOptions& o) {
  const int64_t B = batch.frames.size(0), N = batch.frames.size(1), H = batch.frames.size(3), W = batch.frames.size(4);
  const int64_t E = N * (N - 1);
  const auto T = torch_geo::pose_vec_to_matrix(poses.reshape({B * E, 6})).view({B, E, 4, 4});
  const auto zero = torch::zeros({}, batch.frames.options());
  // The temporal term's own level (coarse-to-fine): every scale's depth resized to it.
  const WindowBatch coarse = downsampled_batch(batch, int64_t{1} << o.temporal_level);
  const auto coarse_unwarped = unwarped_errors(coarse, o);  // the input size's when temporal_level is 0

  torch::Tensor temporal = zero, stereo = zero, smooth = zero;
  for (size_t s = 0; s < disps.size(); ++s) {
    const auto& disp = disps[s];
    // Full resolution (Monodepth2): disparity upsampled to the input. Pyramid (SfMLearner): images and
    // intrinsics downsampled to the disparity, which widens the basin of large image motions.
    const bool pyramid = !o.full_resolution && (disp.size(2) != H || disp.size(3) != W);
    const WindowBatch level = pyramid ? downsampled_batch(batch, H / disp.size(2)) : batch;
    const auto depth = depth_at(level, disp, o);
    if (o.temporal > 0 && (o.temporal_level > 0 || !pyramid))
      temporal = temporal + temporal_photometric_term(coarse, o.temporal_level > 0 ? depth_at(coarse, disp, o) : depth,
                                                      T, coarse_unwarped, o);
    else if (o.temporal > 0)
      temporal = temporal + temporal_photometric_term(level, depth, T, unwarped_errors(level, o), o);
    if (o.stereo > 0) stereo = stereo + stereo_term(level, depth.select(1, 0), o.ssim_weight);
    if (o.smoothness > 0) {
      // At the disparity's own size, against the input images box-filtered to it.
      const int64_t factor = int64_t{1} << s;
      const auto images = batch.frames.view({B * N, 3, H, W});
      const auto img_s = s == 0 ? images : F::avg_pool2d(images, F::AvgPool2dFuncOptions(factor).stride(factor));
      smooth = smooth + edge_aware_smoothness(disp, img_s) / static_cast<double>(factor);
    }
  }
  const double scales = static_cast<double>(disps.size());
  temporal = temporal / scales;
  stereo = stereo / scales;
  smooth = smooth / scales;
  const auto form = o.cycle_scale_free ? CycleForm::scale_free : CycleForm::paper;
  const auto cycle = o.cycle > 0 ? cycle_consistency_loss(T, static_cast<int>(N), form) : zero;

  WindowLoss out;
  out.total = o.temporal * temporal + o.stereo * stereo + o.cycle * cycle + o.smoothness * smooth;
  out.terms = {{"temporal", temporal.item<double>()},
               {"stereo", stereo.item<double>()},
               {"cycle", cycle.item<double>()},
               {"smoothness", smooth.item<double>()}};
  return out;
}

}  // namespace nb
