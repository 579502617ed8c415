#include "nb/torch/window_loader.h"

#include <algorithm>
#include <random>

#include "nb/base/error.h"

namespace nb {

WindowBatch collate(const std::vector<WindowSample>& samples) {
  std::vector<torch::Tensor> f, r, K, T;
  for (const auto& s : samples) {
    f.push_back(s.frames);
    r.push_back(s.right);
    K.push_back(s.K);
    T.push_back(s.T_right_left);
  }
  WindowBatch b;
  b.frames = torch::stack(f);
  b.right = torch::stack(r);
  b.K = torch::stack(K);
  b.K_inv = torch::linalg_inv(b.K);
  b.T_right_left = torch::stack(T);
  return b;
}

WindowLoader::WindowLoader(const WindowDataset& dataset, const LoaderOptions& options)
    : dataset_(dataset), options_(options) {
  if (options.batch_size < 1) fail("batch size must be >= 1, got ", options.batch_size);
  if (options.world_size < 1 || options.rank < 0 || options.rank >= options.world_size)
    fail("loader rank ", options.rank, " is not in 0..", options.world_size - 1);
  if (shard_size() < static_cast<size_t>(options.batch_size))
    fail("dataset has ", dataset.size(), " windows: ", shard_size(), " per rank of ", options.world_size,
         ", fewer than one batch of ", options.batch_size);
  options_.workers = std::max(1, options.workers);
  options_.prefetch = std::max(1, options.prefetch);
}

WindowLoader::~WindowLoader() { stop(); }

size_t WindowLoader::shard_size() const { return dataset_.size() / static_cast<size_t>(options_.world_size); }

size_t WindowLoader::batches_per_epoch() const { return shard_size() / static_cast<size_t>(options_.batch_size); }

void WindowLoader::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
}

void WindowLoader::start_epoch(size_t epoch, size_t first) {
  stop();
  std::vector<size_t> all(dataset_.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  if (options_.shuffle) {
    std::mt19937_64 rng(options_.seed * 1000003u + epoch);
    std::shuffle(all.begin(), all.end(), rng);
  }
  order_.resize(shard_size());
  const size_t world = static_cast<size_t>(options_.world_size), rank = static_cast<size_t>(options_.rank);
  for (size_t i = 0; i < order_.size(); ++i) order_[i] = all[i * world + rank];
  epoch_ = epoch;
  next_to_make_ = next_to_take_ = first;
  end_ = batches_per_epoch();
  ready_.clear();
  error_ = nullptr;
  stopping_ = false;
  for (int w = 0; w < options_.workers; ++w) threads_.emplace_back([this] { work(); });
}

TrainBatch WindowLoader::make_batch(size_t epoch, size_t batch) const {
  std::vector<WindowSample> samples;
  const size_t B = static_cast<size_t>(options_.batch_size);
  // Flip and jitter are seeded by the sample's position in the epoch's shuffle of all windows, so they
  // do not depend on how the epoch is sharded.
  const auto position = [&](size_t k) {
    return (batch * B + k) * static_cast<size_t>(options_.world_size) + static_cast<size_t>(options_.rank);
  };
  for (size_t k = 0; k < B; ++k) {
    samples.push_back(dataset_.get(order_[batch * B + k]));
    if (options_.flip && std::mt19937_64((options_.seed * 104729u + epoch) * 1000003u + position(k))() % 2)
      samples.back() = mirrored(samples.back());
  }
  TrainBatch out;
  out.data = collate(samples);
  if (options_.augment) {
    std::vector<torch::Tensor> jittered;
    for (size_t k = 0; k < B; ++k) {
      const uint64_t seed = (options_.seed * 7919u + epoch) * 1000003u + position(k);
      jittered.push_back(colour_jitter(samples[k].frames, options_.jitter, seed));
    }
    out.input = torch::stack(jittered);
  } else {
    out.input = out.data.frames;
  }
  return out;
}

void WindowLoader::work() {
  for (;;) {
    size_t batch, epoch;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] {
        return stopping_ || next_to_make_ >= end_ ||
               next_to_make_ < next_to_take_ + static_cast<size_t>(options_.prefetch);
      });
      if (stopping_ || next_to_make_ >= end_) return;
      batch = next_to_make_++;
      epoch = epoch_;
    }
    try {
      TrainBatch b = make_batch(epoch, batch);
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.emplace(batch, std::move(b));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    cv_.notify_all();
  }
}

std::optional<TrainBatch> WindowLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_to_take_ >= end_) return std::nullopt;
  cv_.wait(lock, [&] { return error_ || ready_.count(next_to_take_) > 0; });
  if (error_) std::rethrow_exception(error_);
  auto node = ready_.extract(next_to_take_++);
  lock.unlock();
  cv_.notify_all();
  return std::move(node.mapped());
}

}  // namespace nb
