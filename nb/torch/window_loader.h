// Batches of WindowDataset samples made by worker threads ahead of the training loop (prefetch), so the
// net does not wait on PNG decoding. The order is a seeded shuffle per epoch, so a resumed run sees the
// same batches as an uninterrupted one; in distributed training each rank takes its own shard of it.
#pragma once
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "nb/torch/window_batch.h"
#include "nb/torch/window_dataset.h"

namespace nb {

struct LoaderOptions {
  int batch_size = 4;
  int workers = 2;
  int prefetch = 4;  // batches made ahead of the consumer
  bool shuffle = true;
  bool augment = true;  // colour jitter of the network inputs (the losses use the original images)
  bool flip = false;    // mirror half of the windows (seeded), for both the nets and the losses
  ColourJitter jitter;
  uint64_t seed = 0;
  // Distributed sampling (as torch's DistributedSampler with drop_last): every rank shuffles all windows
  // with the same seed and epoch, then takes positions rank, rank + world_size, ... of that order.
  int rank = 0, world_size = 1;
};

struct TrainBatch {
  WindowBatch data;     // original images, for the losses
  torch::Tensor input;  // [B, N, 3, H, W] the (jittered) images the nets see
};

class WindowLoader {
 public:
  WindowLoader(const WindowDataset& dataset, const LoaderOptions& options);
  ~WindowLoader();
  WindowLoader(const WindowLoader&) = delete;
  WindowLoader& operator=(const WindowLoader&) = delete;

  // Windows of this rank's shard per epoch (all ranks the same number; the remainder is dropped).
  size_t shard_size() const;
  // Whole batches of the shard per epoch (the last partial batch is dropped); at least 1.
  size_t batches_per_epoch() const;
  // Starts epoch `epoch` at batch `first` (for resuming); stops any epoch in progress.
  void start_epoch(size_t epoch, size_t first = 0);
  // The next batch of the epoch, or nothing at its end. Rethrows a worker's error (e.g. unreadable image).
  std::optional<TrainBatch> next();

 private:
  TrainBatch make_batch(size_t epoch, size_t batch) const;
  void stop();
  void work();

  const WindowDataset& dataset_;
  LoaderOptions options_;
  std::vector<size_t> order_;
  size_t epoch_ = 0, next_to_make_ = 0, next_to_take_ = 0, end_ = 0;
  std::map<size_t, TrainBatch> ready_;
  std::exception_ptr error_;
  bool stopping_ = false;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::thread> threads_;
};

// Stacks samples into a batch (no jitter); for validation and tests.
WindowBatch collate(const std::vector<WindowSample>& samples);

}  // namespace nb
