// Image files of a sequence folder for the place recognition tools: <dir>/image_<camera>/ when it exists
// (KITTI layout), else the images directly in <dir>; sorted by name.
#pragma once
#include <string>
#include <vector>

namespace nb::place {

std::vector<std::string> list_sequence_images(const std::string& dir, int camera);

}  // namespace nb::place
