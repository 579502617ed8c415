#include "backend/place_recognition/batch_extraction.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"

namespace nb::place {

std::vector<std::vector<Descriptor>> extract_descriptors(const std::vector<std::string>& paths, const OrbConfig& orb,
                                                         int threads, int width, int height,
                                                         const std::function<void(size_t, size_t)>& progress) {
  std::vector<std::vector<Descriptor>> out(paths.size());
  std::atomic<size_t> next{0}, done{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&] {
    const OrbExtractor extractor(orb);
    for (size_t i; (i = next++) < paths.size();) {
      try {
        cv::Mat image = cv::imread(paths[i], cv::IMREAD_GRAYSCALE);
        if (image.empty()) fail(paths[i], ": cannot read image");
        if (width > 0 && height > 0) cv::resize(image, image, cv::Size(width, height), 0, 0, cv::INTER_AREA);
        out[i] = extractor.extract(image).descriptors;
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = paths.size();
      }
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  std::thread reporter;
  std::atomic<bool> finished{false};
  if (progress)
    reporter = std::thread([&] {
      while (!finished) {
        progress(done.load(), paths.size());
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    });
  worker();
  for (auto& t : pool) t.join();
  finished = true;
  if (reporter.joinable()) reporter.join();
  if (error) std::rethrow_exception(error);
  if (progress) progress(paths.size(), paths.size());
  return out;
}

}  // namespace nb::place
