// The CPU block cache: large blocks are reused by size, the idle limit holds, small blocks and the raw
// interface work, and tensors keep their values across reuse and threads.
#include <c10/core/CPUAllocator.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <cstring>
#include <thread>

#include "nb/base/error.h"
#include "nb/torch/cpu_block_cache.h"
#include "nb/torch/runtime.h"

namespace {

constexpr size_t kMiB = size_t{1} << 20;

torch::Tensor block(size_t bytes) { return torch::empty({static_cast<int64_t>(bytes / sizeof(float))}); }

TEST(CpuBlockCache, ReusesFreedBlocksOfTheSameSizeClass) {
  nb::install_cpu_block_cache(256 * kMiB);
  nb::release_cpu_block_cache();
  void* first = nullptr;
  {
    auto t = block(40 * kMiB);
    first = t.data_ptr();
    t.fill_(3.0);
  }
  const auto before = nb::cpu_block_cache_stats();
  EXPECT_GE(before.cached_bytes, 40 * kMiB);
  auto again = block(40 * kMiB - 4096);  // within the same size class
  EXPECT_EQ(again.data_ptr(), first);
  EXPECT_EQ(nb::cpu_block_cache_stats().hits, before.hits + 1);
  again.fill_(1.5);  // a reused block is the tensor's own memory
  EXPECT_EQ(again.sum().item<double>(), 1.5 * static_cast<double>(again.numel()));
  const auto misses = nb::cpu_block_cache_stats().misses;
  auto other = block(80 * kMiB);  // another class: a new block
  EXPECT_EQ(nb::cpu_block_cache_stats().misses, misses + 1);
}

TEST(CpuBlockCache, IdleLimitReturnsBlocksToTheSystem) {
  nb::install_cpu_block_cache(64 * kMiB);
  nb::release_cpu_block_cache();
  const auto large0 = nb::cpu_block_cache_stats().large_bytes;
  {
    std::vector<torch::Tensor> blocks;
    for (int i = 0; i < 4; ++i) blocks.push_back(block(40 * kMiB));
    EXPECT_GE(nb::cpu_block_cache_stats().large_bytes, large0 + 160 * kMiB);
  }
  const auto s = nb::cpu_block_cache_stats();
  EXPECT_LE(s.cached_bytes, 64 * kMiB);  // one 40 MiB block kept, three unmapped
  EXPECT_GE(s.cached_bytes, 40 * kMiB);
  EXPECT_LE(s.large_bytes, large0 + 64 * kMiB);
  nb::release_cpu_block_cache();
  EXPECT_EQ(nb::cpu_block_cache_stats().cached_bytes, 0u);
  nb::install_cpu_block_cache(4096 * kMiB);
}

TEST(CpuBlockCache, SmallBlocksAndRawInterface) {
  nb::install_cpu_block_cache(256 * kMiB);
  nb::release_cpu_block_cache();
  auto* allocator = c10::GetCPUAllocator();
  EXPECT_EQ(allocator->raw_allocate(0), nullptr);  // as libtorch's own allocator
  for (size_t bytes : {size_t{1}, size_t{1000}, 3 * kMiB}) {
    void* p = allocator->raw_allocate(bytes);
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 64, 0u) << bytes;
    std::memset(p, 7, bytes);
    allocator->raw_deallocate(p);
  }
  EXPECT_GE(nb::cpu_block_cache_stats().cached_bytes, 3 * kMiB);  // the large one kept, the small ones freed
  // A block of libtorch's own allocator freed through this one (as oneDNN frees its scratch memory).
  void* foreign = c10::GetDefaultCPUAllocator()->raw_allocate(2 * kMiB);
  const auto cached = nb::cpu_block_cache_stats().cached_bytes;
  allocator->raw_deallocate(foreign);
  EXPECT_EQ(nb::cpu_block_cache_stats().cached_bytes, cached);
  const auto small = torch::arange(10, torch::kFloat64);
  EXPECT_EQ(small.sum().item<double>(), 45.0);
}

TEST(CpuBlockCache, ThreadsAllocatingAndFreeingKeepTheirValues) {
  nb::install_cpu_block_cache(512 * kMiB);
  nb::release_cpu_block_cache();
  const auto before = nb::cpu_block_cache_stats();
  auto work = [](int seed, bool* ok) {
    for (int i = 0; i < 30; ++i) {
      const int64_t n = (seed + i) % 3 == 0 ? 9 << 20 : (1 << 18) + 1024 * i;  // 36 MiB or ~1-1.1 MiB
      auto t = torch::full({n}, static_cast<float>(seed + i));
      if (t.min().item<float>() != seed + i || t.max().item<float>() != seed + i) *ok = false;
    }
  };
  bool ok1 = true, ok2 = true;
  std::thread a(work, 1, &ok1), b(work, 2, &ok2);
  a.join();
  b.join();
  EXPECT_TRUE(ok1);
  EXPECT_TRUE(ok2);
  // Every large block came back: in use none, so all of them are idle (none over the limit here).
  const auto after = nb::cpu_block_cache_stats();
  EXPECT_EQ(after.hits + after.misses - before.hits - before.misses, 60u);
  EXPECT_EQ(after.large_bytes, after.cached_bytes);
}

TEST(CpuBlockCache, MalformedEnvironmentVariableNamesIt) {
  setenv("NB_CPU_CACHE_MIB", "lots", 1);
  try {
    nb::install_cpu_block_cache_from_env();
    ADD_FAILURE() << "no error";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("NB_CPU_CACHE_MIB"), std::string::npos) << e.what();
  }
  unsetenv("NB_CPU_CACHE_MIB");
}

}  // namespace
