#include "nb/torch/cpu_block_cache.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <sys/mman.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <new>
#include <unordered_map>

namespace nb {
namespace {

constexpr size_t kLargeBytes = size_t{1} << 20;    // cached from here on
constexpr size_t kMappedBytes = size_t{32} << 20;  // from here on mapped (glibc's largest mmap threshold)
constexpr size_t kAlignment = 64;                  // libtorch's CPU alignment (AVX-512)

// Sizes rounded up to 8 classes per power of two (at most 12.5 % more), so that near sizes share blocks.
size_t size_class(size_t n) {
  if (n > static_cast<size_t>(PTRDIFF_MAX) / 2) throw std::bad_alloc();
  size_t pow2 = kLargeBytes;
  while (pow2 <= n / 2) pow2 *= 2;
  const size_t step = pow2 / 8;
  return (n + step - 1) / step * step;
}

void* aligned_malloc(size_t n) {
  void* p = nullptr;
  if (posix_memalign(&p, kAlignment, n) != 0) throw std::bad_alloc();
  return p;
}

// A large block from the system: below kMappedBytes from malloc's heap (which keeps its pages: trim
// threshold 1 GiB, nb/app/app.cpp), above it mapped (page-aligned).
void* system_block(size_t size) {
  if (size < kMappedBytes) return aligned_malloc(size);
  void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  return p == MAP_FAILED ? nullptr : p;
}

void release_system_block(void* p, size_t size) {
  if (size < kMappedBytes)
    std::free(p);
  else
    munmap(p, size);
}

class BlockCache {
 public:
  void* allocate(size_t n) {
    if (n < kLargeBytes) return aligned_malloc(n);
    const size_t size = size_class(n);
    std::lock_guard<std::mutex> lock(mutex_);
    void* p = nullptr;
    if (auto it = idle_.find(size); it != idle_.end()) {
      p = it->second;
      idle_.erase(it);
      stats_.cached_bytes -= size;
      ++stats_.hits;
    } else {
      p = system_block(size);
      if (!p) {
        release_locked();  // idle blocks of other sizes may make room
        p = system_block(size);
        if (!p) throw std::bad_alloc();
      }
      stats_.large_bytes += size;
      ++stats_.misses;
    }
    in_use_[p] = size;
    return p;
  }

  void free(void* p) {
    if (!p) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = in_use_.find(p);
    if (it == in_use_.end()) {
      std::free(p);  // a small block, or one of libtorch's own allocator (both from posix_memalign)
      return;
    }
    const size_t size = it->second;
    in_use_.erase(it);
    if (stats_.cached_bytes + size > max_cached_) {
      release(p, size);
      return;
    }
    idle_.emplace(size, p);
    stats_.cached_bytes += size;
  }

  void set_limit(size_t bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    max_cached_ = bytes;
    if (stats_.cached_bytes > max_cached_) release_locked();
  }
  void release_all() {
    std::lock_guard<std::mutex> lock(mutex_);
    release_locked();
  }
  CpuBlockCacheStats stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
  }

 private:
  void release(void* p, size_t size) {
    release_system_block(p, size);
    stats_.large_bytes -= size;
  }
  void release_locked() {
    for (const auto& [size, p] : idle_) release(p, size);
    idle_.clear();
    stats_.cached_bytes = 0;
  }

  std::mutex mutex_;
  std::multimap<size_t, void*> idle_;
  std::unordered_map<void*, size_t> in_use_;
  size_t max_cached_ = 0;
  CpuBlockCacheStats stats_;
};

// Neither is ever destroyed: tensors may be freed, and libtorch may allocate, during static destruction.
BlockCache& cache() {
  static auto* c = new BlockCache;
  return *c;
}

void delete_block(void* p) { cache().free(p); }

struct CachingCpuAllocator final : c10::Allocator {
  // libtorch 1.13 declares allocate const; 2.3+ non-const, with copy_data pure. Both signatures are
  // given (no `override`), so that either version finds its own.
  c10::DataPtr allocate(size_t n) const { return make(n); }
  c10::DataPtr allocate(size_t n) { return make(n); }
  void copy_data(void* dest, const void* src, std::size_t count) const { std::memcpy(dest, src, count); }
  c10::DeleterFnPtr raw_deleter() const override { return &delete_block; }

 private:
  static c10::DataPtr make(size_t n) {
    void* p = n == 0 ? nullptr : cache().allocate(n);
    return {p, p, &delete_block, c10::Device(c10::DeviceType::CPU)};
  }
};

std::atomic<bool> g_installed{false};

}  // namespace

void install_cpu_block_cache(size_t max_cached_bytes) {
  cache().set_limit(max_cached_bytes);
  static const bool once = [] {
    // Priority above libtorch's default CPU allocator (0), which registers itself statically.
    c10::SetCPUAllocator(new CachingCpuAllocator, 1);
    return true;
  }();
  g_installed = once;
}

bool cpu_block_cache_installed() { return g_installed; }
CpuBlockCacheStats cpu_block_cache_stats() { return cache().stats(); }
void release_cpu_block_cache() { cache().release_all(); }

}  // namespace nb
