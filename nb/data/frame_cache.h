// Frame cache (nb_prepare): a KITTI-layout copy of a dataset at the network's input size, so the loader
// decodes small uncompressed images and its resize is a no-op; frame_cache.json records how it was made.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace nb {

struct FrameCacheOptions {
  std::string source;                  // dataset root holding sequences/ (and poses/, loops/)
  std::vector<std::string> sequences;  // empty: every folder in <source>/sequences
  int width = 416, height = 128;
  std::vector<int> cameras{2, 3};  // cameras 0, 1 are stored grey, 2, 3 colour (KITTI's); absent ones skipped
  // "pnm": binary PNM, ~10x faster to decode than PNG at 416x128, ~1.5x larger; "png": lossless too.
  std::string format = "pnm";
  int png_compression = 1;  // zlib level 0-9 of "png"
  int threads = 1;
};

struct FrameCacheInfo {
  std::string source;  // absolute path of the source root
  int width = 0, height = 0;
  std::vector<std::string> sequences;
  std::vector<int> cameras;
  std::string format;
  int png_compression = 0;
  size_t images = 0;  // images written by this run
};

// Writes under `out`: sequences/XX/image_<camera>/NNNNNN.<format> (each frame present in the source, as
// KittiSequence::image(camera, frame, camera >= 2, width, height) returns it), calib.txt with P0-P3
// scaled to the size, times.txt, depth_<camera>/ (copied at the native size, as validation reads it),
// poses/XX.txt and loops/XX*.txt (copied); then frame_cache.json. Re-running into a cache adds
// sequences; a cache of another size, format or source, or `out` = source: nb::Error naming the path.
// `progress` draws a bar on stderr.
FrameCacheInfo prepare_frame_cache(const FrameCacheOptions& options, const std::string& out, bool progress = false);

// "<root>/frame_cache.json".
std::string frame_cache_marker(const std::string& root);
// The marker of `root`, or nothing if it is not a frame cache. Malformed: nb::Error naming the file.
std::optional<FrameCacheInfo> read_frame_cache_info(const std::string& root);
// nb::Error naming the marker if `root` is a frame cache made at another size than (width, height):
// resizing cached frames again would quietly train on twice-resampled images.
void check_frame_cache_size(const std::string& root, int width, int height);

}  // namespace nb
