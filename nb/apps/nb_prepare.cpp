// nb_prepare: writes a frame cache (nb/data/frame_cache.h), a KITTI-layout copy of a dataset at the
// network's input size that nb_train reads through data.root without decoding full-size PNGs.
#include <CLI/CLI.hpp>
#include <chrono>
#include <iomanip>
#include <iostream>

#include "nb/app/app.h"
#include "nb/base/seconds_since.h"
#include "nb/data/frame_cache.h"

int main(int argc, char** argv) {
  CLI::App cli("Resize a KITTI-layout dataset to the network's input size, for a loader that keeps a GPU fed");
  nb::FrameCacheOptions o;
  std::string out;
  bool quiet = false;
  cli.add_option("--data", o.source, "Dataset root (sequences/, poses/)")->required();
  cli.add_option("--out", out, "Cache root: use it as data.root (frame_cache.json records size and source)")
      ->required();
  cli.add_option("--width", o.width, "Width of the cached frames (the training config's data.width)")
      ->check(CLI::Range(8, 8192));
  cli.add_option("--height", o.height, "Height (data.height)")->check(CLI::Range(8, 8192));
  cli.add_option("--seq", o.sequences, "Sequences to prepare (default: all of <data>/sequences)");
  cli.add_option("--cameras", o.cameras, "Cameras (0, 1 grey; 2, 3 colour)")->check(CLI::Range(0, 3));
  cli.add_option("--format", o.format, "Image files: pnm (binary, fastest to decode) or png (~2/3 of the size)")
      ->check(CLI::IsMember({"pnm", "png"}));
  cli.add_option("--png-compression", o.png_compression, "zlib level of --format png")->check(CLI::Range(0, 9));
  cli.add_flag("--quiet", quiet, "No progress bar");
  return nb::run_app(cli, argc, argv, [&] {
    o.threads = nb::app_threads();
    const auto start = std::chrono::steady_clock::now();
    const nb::FrameCacheInfo info = nb::prepare_frame_cache(o, out, !quiet);
    const double s = nb::seconds_since(start);
    std::cout << std::fixed << std::setprecision(1) << "frame cache " << out << ": " << info.images << " images at "
              << info.width << "x" << info.height << " in " << s << " s (" << info.images / s
              << " images/s); sequences:";
    for (const auto& name : info.sequences) std::cout << ' ' << name;
    std::cout << "\n";
    return 0;
  });
}
