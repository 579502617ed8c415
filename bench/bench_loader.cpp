// Loader throughput: images/s through WindowDataset + WindowLoader (decode, resize, colour jitter, batches:
// nb_train's path) from KITTI-size PNGs and from frame caches (nb_prepare) at the network size, per worker
// count, with the process CPU time per image (what an image costs on a machine that is not shared).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>

#include <sys/resource.h>

#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/data/frame_cache.h"
#include "nb/io/atomic_file.h"
#include "nb/torch/runtime.h"
#include "nb/torch/window_loader.h"

namespace {
namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double load_average() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : 0.0;
}

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// A KITTI-size sequence "00" of `frames` stereo frames made of the real 1241x376 PNGs of ../shared/data
// (frames 0 and 1 of sequence 00, alternately, byte for byte), with the real calib.
void make_kitti_size_sequence(const std::string& kitti, const std::string& root, int frames) {
  const fs::path src = fs::path(kitti) / "sequences" / "00", dst = fs::path(root) / "sequences" / "00";
  if (!fs::exists(src / "image_2" / "000001.png"))
    nb::fail("real KITTI frames not found: ", (src / "image_2").string());
  fs::create_directories(dst);
  fs::copy_file(src / "calib.txt", dst / "calib.txt", fs::copy_options::overwrite_existing);
  nb::write_file_atomic((dst / "times.txt").string(), [&](std::ostream& os) {
    os << std::scientific << std::setprecision(6);
    for (int f = 0; f < frames; ++f) os << f * 0.1 << '\n';
  });
  for (const char* cam : {"image_2", "image_3"}) {
    fs::create_directories(dst / cam);
    for (int f = 0; f < frames; ++f) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.png", f);
      fs::copy_file(src / cam / (f % 2 ? "000001.png" : "000000.png"), dst / cam / name,
                    fs::copy_options::overwrite_existing);
    }
  }
}

// Mean size of the stereo images (image_2, image_3) of a sequence folder.
double image_mib(const fs::path& dir) {
  double bytes = 0, files = 0;
  for (const char* cam : {"image_2", "image_3"})
    for (const auto& e : fs::directory_iterator(dir / cam)) {
      bytes += static_cast<double>(e.file_size());
      ++files;
    }
  return files > 0 ? bytes / files / (1 << 20) : 0;
}

struct Rate {
  double images_per_s, cpu_ms_per_image;
};

// `batches` batches after one untimed batch (thread start, first reads), across epochs as needed.
Rate measure(const nb::WindowDatasetOptions& data, int workers, int batch_size, int batches, bool augment) {
  const nb::WindowDataset dataset(data);
  nb::LoaderOptions lo;
  lo.batch_size = batch_size;
  lo.workers = workers;
  lo.augment = augment;
  lo.seed = 1;
  nb::WindowLoader loader(dataset, lo);
  size_t epoch = 0;
  loader.start_epoch(epoch);
  const auto take = [&] {
    if (loader.next()) return;
    loader.start_epoch(++epoch);
    if (!loader.next()) nb::fail("empty epoch");
  };
  take();
  const double cpu0 = cpu_seconds();
  const auto t0 = clock_type::now();
  for (int b = 0; b < batches; ++b) take();
  const double wall = seconds_since(t0), cpu = cpu_seconds() - cpu0;
  const double images = static_cast<double>(batches) * batch_size * (data.window + 1);  // N left + 1 right
  return {images / wall, 1000 * cpu / images};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("Loader throughput from KITTI-size PNGs and from nb_prepare's frame cache");
  std::string source, seq = "00", work = (fs::temp_directory_path() / "nb_bench_loader").string(),
                      kitti = std::string(NB_SHARED_DATA_DEFAULT) + "/kitti";
  int frames = 100, width = 416, height = 128, window = 3, batch = 4, batches = 12;
  std::vector<int> workers{1, 2};
  std::vector<std::string> formats{"pnm", "png"};
  double gpu_step_ms = 0;
  bool no_augment = false;
  cli.add_option("--source", source, "KITTI-layout root at full size (default: a sequence of real KITTI frames)");
  cli.add_option("--seq", seq, "Sequence of --source");
  cli.add_option("--kitti", kitti, "Real KITTI frames for the default source (../shared/data/kitti)");
  cli.add_option("--frames", frames, "Frames of the default source")->check(CLI::Range(8, 100000));
  cli.add_option("--work", work,
                 "Folder for the default source (kitti_size/) and the caches (cache_<format>/), replaced");
  cli.add_option("--width", width);
  cli.add_option("--height", height);
  cli.add_option("--window", window);
  cli.add_option("--batch", batch);
  cli.add_option("--batches", batches, "Timed batches per row")->check(CLI::PositiveNumber);
  cli.add_option("--workers", workers, "Loader worker counts")->check(CLI::PositiveNumber);
  cli.add_option("--formats", formats, "Image formats of the caches (png: zlib level 1)")
      ->check(CLI::IsMember({"pnm", "png"}));
  cli.add_flag("--no-augment", no_augment, "No colour jitter (nb_train's loader.augment: false)");
  cli.add_option("--gpu-step-ms", gpu_step_ms,
                 "A GPU training step (estimate): adds the loader's multiple of its demand");
  return nb::run_app(
      cli, argc, argv,
      [&] {
        const double load_start = load_average();
        if (source.empty()) {
          source = (fs::path(work) / "kitti_size").string();
          seq = "00";
          fs::remove_all(source);
          make_kitti_size_sequence(kitti, source, frames);
        }
        const nb::KittiSequence src(source, seq);
        struct Row {
          std::string name, root;
          double mib_per_image;
        };
        std::vector<Row> rows{
            {"PNG " + std::to_string(src.width()) + "x" + std::to_string(src.height()), source, image_mib(src.dir())}};
        std::printf("frame caches (nb_prepare, %d threads):\n", nb::app_threads());
        for (const std::string& format : formats) {
          nb::FrameCacheOptions o;
          o.source = source;
          o.sequences = {seq};
          o.width = width;
          o.height = height;
          o.format = format;
          o.threads = nb::app_threads();
          const std::string root = (fs::path(work) / ("cache_" + format)).string();
          fs::remove_all(root);
          const auto t0 = clock_type::now();
          const nb::FrameCacheInfo info = nb::prepare_frame_cache(o, root);
          const double s = seconds_since(t0);
          std::printf("  %s: %zu images in %.1f s (%.1f images/s)\n", format.c_str(), info.images, s, info.images / s);
          rows.push_back({"cache " + std::to_string(width) + "x" + std::to_string(height) + " " + format, root,
                          image_mib(nb::kitti_sequence_dir(root, seq))});
        }

        const int per_step = batch * (window + 1);
        std::printf(
            "\nloader: WindowDataset + WindowLoader, %dx%d, N = %d, batch %d (%d images a step), %s, "
            "%d timed batches a row, %d threads; load average %.1f at the start\n",
            width, height, window, batch, per_step, no_augment ? "no jitter" : "colour jitter", batches,
            nb::app_threads(), load_start);
        std::printf("| source | MiB/image | workers | images/s | steps/s | CPU ms/image |%s\n",
                    gpu_step_ms > 0 ? " x GPU demand |" : "");
        std::printf("|---|---|---|---|---|---|%s\n", gpu_step_ms > 0 ? "---|" : "");
        for (const Row& row : rows)
          for (int w : workers) {
            nb::WindowDatasetOptions data;
            data.root = row.root;
            data.sequences = {seq};
            data.width = width;
            data.height = height;
            data.window = window;
            const Rate r = measure(data, w, batch, batches, !no_augment);
            std::printf("| %s | %.3f | %d | %.1f | %.2f | %.2f |", row.name.c_str(), row.mib_per_image, w,
                        r.images_per_s, r.images_per_s / per_step, r.cpu_ms_per_image);
            if (gpu_step_ms > 0) std::printf(" %.2f |", r.images_per_s / (per_step * 1000.0 / gpu_step_ms));
            std::printf("\n");
            std::fflush(stdout);
          }
        if (gpu_step_ms > 0)
          std::printf("GPU demand: %d images per %.1f ms step = %.0f images/s (4x: %.0f)\n", per_step, gpu_step_ms,
                      per_step * 1000.0 / gpu_step_ms, 4 * per_step * 1000.0 / gpu_step_ms);
        std::printf("load average %.1f at the end; files are in the page cache (decoding, not disk reads, is timed)\n",
                    load_average());
        return 0;
      },
      nb::set_torch_threads);
}
