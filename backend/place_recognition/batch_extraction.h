// ORB descriptors of many image files on several threads (vocabulary training, benchmarks).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "backend/place_recognition/orb_extractor.h"

namespace nb::place {

// Images are read as grey and resized to (width, height) when both are > 0, at most `threads` at a time
// (nb::parallel_for). `progress(done, total)` is called after each image, one call at a time. nb::Error
// naming the file if one cannot be read.
std::vector<std::vector<Descriptor>> extract_descriptors(const std::vector<std::string>& paths, const OrbConfig& orb,
                                                         int threads, int width = 0, int height = 0,
                                                         const std::function<void(size_t, size_t)>& progress = {});

}  // namespace nb::place
