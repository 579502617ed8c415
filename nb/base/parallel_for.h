// The one way the project runs independent items in parallel: OpenCV's pool, whose size run_app sets
// from --threads, so every parallel loop honours --threads.
#pragma once
#include <cstddef>
#include <functional>

namespace nb {

// Runs body(i) for every i in [0, count), at most `threads` items at a time and never more than
// cv::getNumThreads() (<= 0: cv::getNumThreads() itself); the calling thread takes part. Items are handed
// out one by one, so when each writes only its own results they do not depend on the thread count. The
// first exception a body throws is rethrown here once the running items end; items not yet started are
// skipped. Inside another parallel loop it runs serially (OpenCV does not nest).
void parallel_for(size_t count, const std::function<void(size_t)>& body, int threads = 0);

}  // namespace nb
