// libtorch's CPU allocator with a cache of large blocks: freed blocks of 1 MiB or more are kept and
// reused by size class, so a training step does not fault its activations' pages in again each time
// (glibc maps every block above 32 MiB afresh; bench_train --profile: README, nb_train).
#pragma once
#include <cstddef>

namespace nb {

struct CpuBlockCacheStats {
  size_t cached_bytes = 0;  // idle large blocks held for reuse
  size_t large_bytes = 0;   // all large blocks, idle or in use
  size_t hits = 0, misses = 0;
};

// Installs the allocator for every CPU tensor allocated afterwards (once per process; later calls only
// change the limit). A freed block that would take the idle blocks beyond `max_cached_bytes` is
// returned to the system instead. Blocks under 1 MiB go to malloc, 64-byte aligned as libtorch's own
// allocator does; zero bytes give a null pointer, as there.
void install_cpu_block_cache(size_t max_cached_bytes);
// Whether it is installed, and its counters.
bool cpu_block_cache_installed();
CpuBlockCacheStats cpu_block_cache_stats();
// Returns every idle block to the system (e.g. before a phase with other tensor sizes).
void release_cpu_block_cache();

}  // namespace nb
