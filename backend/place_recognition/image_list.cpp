#include "backend/place_recognition/image_list.h"

#include <algorithm>
#include <filesystem>

#include "nb/base/error.h"

namespace nb::place {

std::vector<std::string> list_sequence_images(const std::string& dir, int camera) {
  namespace fs = std::filesystem;
  fs::path folder = fs::path(dir) / ("image_" + std::to_string(camera));
  if (!fs::is_directory(folder)) folder = dir;
  if (!fs::is_directory(folder)) fail(dir, ": not a directory");
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(folder)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (entry.is_regular_file() &&
        (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm" || ext == ".pnm"))
      out.push_back(entry.path().string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) fail(folder.string(), ": no images (png, jpg, pgm, ppm, pnm)");
  return out;
}

}  // namespace nb::place
