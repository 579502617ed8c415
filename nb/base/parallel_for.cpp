// nb::parallel_for on cv::parallel_for_: one stripe per worker, each taking the next item.
#include "nb/base/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>

#include <opencv2/core/utility.hpp>

namespace nb {

void parallel_for(size_t count, const std::function<void(size_t)>& body, int threads) {
  const int pool = std::max(1, cv::getNumThreads());
  const size_t workers = std::min(count, static_cast<size_t>(threads > 0 ? std::min(threads, pool) : pool));
  if (workers <= 1) {
    for (size_t i = 0; i < count; ++i) body(i);
    return;
  }
  // Items are taken one by one rather than split into fixed ranges: frames and rows differ in cost.
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  // Exceptions stay inside the stripes: not every OpenCV backend carries them out (OpenMP terminates).
  cv::parallel_for_(
      cv::Range(0, static_cast<int>(workers)),
      [&](const cv::Range&) {
        for (size_t i; (i = next++) < count;) {
          try {
            body(i);
          } catch (...) {
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
            next = count;
          }
        }
      },
      static_cast<double>(workers));
  if (error) std::rethrow_exception(error);
}

}  // namespace nb
