// Wall-clock seconds since a steady_clock time point: the one way the tools time their stages.
#pragma once
#include <chrono>

namespace nb {

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace nb
