#include "train/gradient_buckets.h"

#include <algorithm>

#include "nb/base/error.h"

namespace nb {

namespace {
std::vector<torch::Tensor> trainable(std::vector<torch::Tensor> parameters) {
  parameters.erase(
      std::remove_if(parameters.begin(), parameters.end(), [](const torch::Tensor& p) { return !p.requires_grad(); }),
      parameters.end());
  return parameters;
}
}  // namespace

GradientBuckets::GradientBuckets(std::vector<torch::Tensor> parameters, Communicator& comm, int64_t bucket_bytes)
    : parameters_(trainable(std::move(parameters))),
      bucket_of_(parameters_.size()),
      offset_of_(parameters_.size()),
      arrived_(parameters_.size()),
      comm_(comm) {
  // Backward produces gradients roughly in reverse order of the parameters, so buckets are filled from
  // the last parameter on; the first bucket can then be reduced while the rest of backward runs.
  int64_t bytes = 0;
  for (size_t k = parameters_.size(); k-- > 0;) {
    const auto& p = parameters_[k];
    const int64_t size = p.numel() * static_cast<int64_t>(p.element_size());
    const bool fits = !buckets_.empty() && bytes + size <= bucket_bytes &&
                      p.options().type_equal(parameters_[buckets_.back().members.front()].options()) &&
                      p.device() == parameters_[buckets_.back().members.front()].device();
    if (!fits) {
      buckets_.emplace_back();
      bytes = 0;
    }
    bucket_of_[k] = buckets_.size() - 1;
    buckets_.back().members.push_back(k);
    bytes += size;
  }
  for (auto& b : buckets_) {
    int64_t numel = 0;
    for (size_t k : b.members) {
      offset_of_[k] = static_cast<size_t>(numel);
      numel += parameters_[k].numel();
    }
    b.flat = torch::zeros({numel}, parameters_[b.members.front()].options());
  }
  for (size_t k = 0; k < parameters_.size(); ++k)
    hooks_.push_back(parameters_[k].register_hook([this, k](const torch::Tensor& grad) { on_gradient(k, grad); }));
}

GradientBuckets::~GradientBuckets() {
  for (size_t k = 0; k < parameters_.size(); ++k) parameters_[k].remove_hook(hooks_[k]);
}

void GradientBuckets::begin_step() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& b : buckets_) {
    b.pending = b.members.size();
    b.reduction.reset();
  }
  std::fill(arrived_.begin(), arrived_.end(), false);
  next_launch_ = 0;
  in_step_ = true;
}

void GradientBuckets::on_gradient(size_t k, const torch::Tensor& grad) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!in_step_) return;  // a backward outside training (e.g. a test's probe) is not reduced
  if (arrived_[k]) fail("parameter ", k, " received two gradients in one step (backward called twice?)");
  auto& b = buckets_[bucket_of_[k]];
  torch::NoGradGuard no_grad;
  b.flat.narrow(0, static_cast<int64_t>(offset_of_[k]), grad.numel()).copy_(grad.reshape(-1));
  arrived_[k] = true;
  --b.pending;
  launch_ready();
}

void GradientBuckets::launch_ready() {
  while (next_launch_ < buckets_.size() && buckets_[next_launch_].pending == 0) {
    auto& b = buckets_[next_launch_++];
    b.reduction = comm_.all_reduce_sum_async(b.flat, "the gradient all-reduce");
  }
}

void GradientBuckets::finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!in_step_) fail("GradientBuckets::finish() without begin_step()");
    torch::NoGradGuard no_grad;
    for (size_t k = 0; k < parameters_.size(); ++k) {
      if (arrived_[k]) continue;
      auto& b = buckets_[bucket_of_[k]];
      b.flat.narrow(0, static_cast<int64_t>(offset_of_[k]), parameters_[k].numel()).zero_();
      arrived_[k] = true;
      --b.pending;
    }
    launch_ready();
    in_step_ = false;
  }
  const double world = static_cast<double>(comm_.world_size());
  torch::NoGradGuard no_grad;
  for (auto& b : buckets_) {
    b.reduction->wait();
    b.reduction.reset();
    b.flat.div_(world);
    for (size_t k : b.members) {
      auto& p = parameters_[k];
      const auto mean = b.flat.narrow(0, static_cast<int64_t>(offset_of_[k]), p.numel()).view_as(p);
      if (p.grad().defined())
        p.mutable_grad().copy_(mean);
      else
        p.mutable_grad() = mean.clone();
    }
  }
}

}  // namespace nb
