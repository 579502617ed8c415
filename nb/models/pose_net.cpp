#include "nb/models/pose_net.h"

#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/conv.h>

#include "nb/base/error.h"

namespace nb {

PoseNetImpl::PoseNetImpl(const PoseNetOptions& options) : options_(options) {
  namespace nn = torch::nn;
  if (options.window < 2) fail("pose net window must be >= 2 frames, got ", options.window);
  if (options.widths.size() != 7) fail("pose net needs 7 conv widths, got ", options.widths.size());
  const int64_t kernels[7] = {7, 5, 3, 3, 3, 3, 3};
  nn::Sequential seq;
  int64_t in = 3 * options.window;
  for (int l = 0; l < 7; ++l) {
    seq->push_back(nn::Conv2d(nn::Conv2dOptions(in, options.widths[l], kernels[l]).stride(2).padding(kernels[l] / 2)));
    seq->push_back(nn::ReLU(true));
    in = options.widths[l];
  }
  seq->push_back(nn::Conv2d(nn::Conv2dOptions(in, in, 1)));
  seq->push_back(nn::ReLU(true));
  const int64_t edges = static_cast<int64_t>(options.window) * (options.window - 1);
  seq->push_back(nn::Conv2d(nn::Conv2dOptions(in, 6 * edges, 1)));
  body = register_module("body", seq);
}

torch::Tensor PoseNetImpl::forward(const torch::Tensor& frames) {
  if (frames.size(1) != 3 * options_.window)
    fail("pose net expects ", 3 * options_.window, " input channels, got ", frames.size(1));
  const auto x = (frames - 0.45) / 0.225;
  // The batch size stays symbolic (-1) so that a traced module takes any batch.
  const int64_t edges = static_cast<int64_t>(options_.window) * (options_.window - 1);
  const auto predict = [&](const torch::Tensor& input) {
    return body->forward(input).mean({2, 3}).view({-1, edges, 6});
  };
  auto out = predict(x);
  if (options_.mirror_symmetric) {
    // x -> -x in every camera: T_to_from's tx, ry, rz change sign (see mirrored() in nb/torch/window_dataset.h).
    const auto sign = torch::tensor({-1.0f, 1.0f, 1.0f, 1.0f, -1.0f, -1.0f}, out.options());
    out = (out + predict(x.flip({3})) * sign) / 2;
  }
  const auto t = out.slice(2, 0, 3) * options_.translation_scale;
  const auto r = out.slice(2, 3, 6) * options_.rotation_scale;
  return torch::cat({t, r}, 2);
}

}  // namespace nb
