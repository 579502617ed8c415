// Distributed data-parallel plumbing on torch.distributed's C++ engine (c10d): TCPStore rendezvous, a
// Gloo (CPU) or NCCL (CUDA) process group, and collectives whose failures name the rank that was lost.
#pragma once
#include <torch/types.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace nb {

struct DistributedOptions {
  int world_size = 1;
  int rank = 0;
  int local_rank = -1;  // this machine's GPU index on CUDA (-1: rank modulo the GPU count)
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::string backend = "auto";  // auto (NCCL on CUDA where libtorch has it, else Gloo) | gloo | nccl
  double timeout_s = 300;        // a peer that does not join, or stops answering, for this long is lost
  bool enabled() const { return world_size > 1; }
};

// WORLD_SIZE, RANK, LOCAL_RANK, MASTER_ADDR, MASTER_PORT as torchrun sets them (unset: the defaults).
// A malformed value: nb::Error naming the variable.
DistributedOptions distributed_options_from_env();
// Checks ranges (world size >= 1, rank in 0..world-1, port 1..65535, timeout > 0, backend name).
void validate(const DistributedOptions& options);

// A pending collective; wait() throws nb::Error naming the lost rank when a peer failed.
class PendingCollective {
 public:
  virtual ~PendingCollective() = default;
  virtual void wait() = 0;
};

class Communicator {
 public:
  // Joins the run: rank 0 hosts the TCPStore at master_addr:master_port, every rank announces itself
  // with `fingerprint` (the resolved config as "key: value" lines: a rank whose lines differ is refused, naming the
  // first key), and waits up to timeout_s for the others, naming the ranks that did not join.
  static std::unique_ptr<Communicator> connect(const DistributedOptions& options, const c10::Device& device,
                                               const std::string& fingerprint);
  virtual ~Communicator() = default;

  virtual int rank() const = 0;
  virtual int world_size() const = 0;
  virtual std::string backend() const = 0;
  virtual c10::Device device() const = 0;  // where the collectives' tensors live (NCCL: the GPU)

  // Sum over ranks, in place; async returns at once (the tensor must stay alive until wait()).
  virtual std::unique_ptr<PendingCollective> all_reduce_sum_async(torch::Tensor& tensor, const std::string& what) = 0;
  void all_reduce_sum(torch::Tensor& tensor, const std::string& what) { all_reduce_sum_async(tensor, what)->wait(); }
  // Rank 0's values into `tensors` on every rank, in place.
  virtual void broadcast(std::vector<torch::Tensor>& tensors, const std::string& what) = 0;
  virtual void barrier(const std::string& what) = 0;
};

// True on every rank if `flag` is true on any rank (one all-reduce); without a communicator: `flag`.
bool any_rank(Communicator* comm, bool flag, const std::string& what);

}  // namespace nb
