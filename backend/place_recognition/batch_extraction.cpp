#include "backend/place_recognition/batch_extraction.h"

#include <mutex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"

namespace nb::place {

std::vector<std::vector<Descriptor>> extract_descriptors(const std::vector<std::string>& paths, const OrbConfig& orb,
                                                         int threads, int width, int height,
                                                         const std::function<void(size_t, size_t)>& progress) {
  std::vector<std::vector<Descriptor>> out(paths.size());
  size_t done = 0;
  std::mutex progress_mutex;
  parallel_for(
      paths.size(),
      [&](size_t i) {
        cv::Mat image = cv::imread(paths[i], cv::IMREAD_GRAYSCALE);
        if (image.empty()) fail(paths[i], ": cannot read image");
        if (width > 0 && height > 0) cv::resize(image, image, cv::Size(width, height), 0, 0, cv::INTER_AREA);
        // An extractor per image: it is not thread-safe, and making one costs nothing beside ORB itself.
        out[i] = OrbExtractor(orb).extract(image).descriptors;
        if (!progress) return;
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, paths.size());
      },
      threads);
  return out;
}

}  // namespace nb::place
