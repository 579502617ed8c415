// libtorch's CPU allocator with a cache of large blocks: blocks glibc would map and unmap on every
// allocation (>= 32 MiB, its largest mmap threshold) are kept and reused, so a training step does not
// fault in its activations' pages again each time (bench_train --profile: README, nb_train).
#pragma once
#include <cstddef>

namespace nb {

struct CpuBlockCacheStats {
  size_t cached_bytes = 0;  // idle large blocks held for reuse
  size_t mapped_bytes = 0;  // all large blocks, idle or in use
  size_t hits = 0, misses = 0;
};

// Installs the allocator for every CPU tensor allocated afterwards (once per process; later calls only
// change the limit). Idle blocks beyond `max_cached_bytes` are returned to the system. Smaller blocks
// go to malloc, 64-byte aligned as libtorch's own allocator does.
void install_cpu_block_cache(size_t max_cached_bytes);
// Whether it is installed, and its counters.
bool cpu_block_cache_installed();
CpuBlockCacheStats cpu_block_cache_stats();
// Returns every idle block to the system (e.g. before a phase with other tensor sizes).
void release_cpu_block_cache();

}  // namespace nb
