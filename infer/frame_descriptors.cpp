#include "infer/frame_descriptors.h"

#include <algorithm>

#include "nb/base/error.h"

namespace nb {

std::vector<std::vector<float>> describe_frames(const DescriptorFunction& describe,
                                                const std::vector<torch::Tensor>& frames, const c10::Device& device) {
  torch::NoGradGuard no_grad;
  std::vector<std::vector<float>> out;
  out.reserve(frames.size());
  for (size_t t0 = 0; t0 < frames.size(); t0 += kDescribeBatch) {
    const size_t t1 = std::min(frames.size(), t0 + kDescribeBatch);
    const torch::Tensor d = describe(torch::stack(c10::ArrayRef<torch::Tensor>(frames.data() + t0, t1 - t0)).to(device))
                                .to(torch::kCPU, torch::kFloat32)
                                .contiguous();
    if (d.dim() != 2 || d.size(0) != static_cast<int64_t>(t1 - t0))
      fail("describe: ", t1 - t0, " frames gave descriptors of shape ", d.sizes());
    if (!torch::isfinite(d).all().item<bool>()) fail("describe: non-finite descriptors for frames ", t0, "-", t1 - 1);
    for (int64_t k = 0; k < d.size(0); ++k)
      out.emplace_back(d[k].data_ptr<float>(), d[k].data_ptr<float>() + d.size(1));
  }
  return out;
}

}  // namespace nb
