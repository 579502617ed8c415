// Data-parallel gradient averaging overlapped with the backward pass, as torch's DDP does it: parameters
// grouped into buckets of ~25 MiB in reverse order, each bucket all-reduced as soon as its gradients are done.
#pragma once
#include <torch/types.h>

#include <memory>
#include <mutex>
#include <vector>

#include "train/communicator.h"

namespace nb {

class GradientBuckets {
 public:
  // Registers a gradient hook on every parameter that requires a gradient (removed by the destructor).
  GradientBuckets(std::vector<torch::Tensor> parameters, Communicator& comm, int64_t bucket_bytes = 25 << 20);
  ~GradientBuckets();
  GradientBuckets(const GradientBuckets&) = delete;
  GradientBuckets& operator=(const GradientBuckets&) = delete;

  // Call before backward(): the hooks then fill and launch buckets as gradients arrive.
  void begin_step();
  // Call after backward(): launches what is left (parameters without a gradient count as zero), waits,
  // and writes the mean over ranks into every parameter's .grad.
  void finish();
  size_t bucket_count() const { return buckets_.size(); }

 private:
  struct Bucket {
    torch::Tensor flat;           // the bucket's gradients, concatenated
    std::vector<size_t> members;  // parameter indices
    size_t pending = 0;           // members whose gradient has not arrived this step
    std::unique_ptr<PendingCollective> reduction;
  };
  void on_gradient(size_t parameter, const torch::Tensor& grad);
  void launch_ready();  // launches buckets in index order (every rank must issue collectives in one order)

  std::vector<torch::Tensor> parameters_;
  std::vector<unsigned> hooks_;
  std::vector<size_t> bucket_of_, offset_of_;
  std::vector<bool> arrived_;
  std::vector<Bucket> buckets_;
  size_t next_launch_ = 0;
  bool in_step_ = false;
  Communicator& comm_;
  std::mutex mutex_;
};

}  // namespace nb
