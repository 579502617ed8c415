#include "train/weight_average.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>

#include "nb/base/error.h"

namespace nb {
namespace {

// The tensors of `module` in a fixed order: parameters, then buffers.
std::vector<torch::Tensor> tensors(torch::nn::Module& module) {
  std::vector<torch::Tensor> t = module.parameters();
  for (const auto& b : module.buffers()) t.push_back(b);
  return t;
}

void blend(torch::nn::Module& average, torch::nn::Module& weights, double d) {
  const std::vector<torch::Tensor> a = tensors(average), w = tensors(weights);
  if (a.size() != w.size()) fail("weight average: the averaged nets do not match the trained ones");
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].is_floating_point())
      a[i].mul_(d).add_(w[i], 1.0 - d);
    else
      a[i].copy_(w[i]);
  }
}

}  // namespace

WeightAverage::WeightAverage(DepthNet& depth_net, PoseNet& pose_net, const c10::Device& device, double decay)
    : decay_(decay) {
  if (!(decay > 0 && decay < 1)) fail("weight average: decay ", decay, " is not in (0, 1)");
  // Building the nets draws initial weights from torch's random stream; it is put back, so a run with
  // the average trains exactly as one without.
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  const torch::Tensor rng = generator.get_state();
  depth = DepthNet(depth_net->options());
  pose = PoseNet(pose_net->options());
  generator.set_state(rng);
  depth->to(device);
  pose->to(device);
  for (auto& p : depth->parameters()) p.set_requires_grad(false);
  for (auto& p : pose->parameters()) p.set_requires_grad(false);
  torch::NoGradGuard no_grad;
  blend(*depth, *depth_net, 0.0);
  blend(*pose, *pose_net, 0.0);
}

double WeightAverage::decay_at(long long step) const {
  return std::min(decay_, (1.0 + static_cast<double>(step)) / (10.0 + static_cast<double>(step)));
}

void WeightAverage::update(DepthNet& depth_net, PoseNet& pose_net, long long step) {
  torch::NoGradGuard no_grad;
  const double d = decay_at(step);
  blend(*depth, *depth_net, d);
  blend(*pose, *pose_net, d);
}

}  // namespace nb
