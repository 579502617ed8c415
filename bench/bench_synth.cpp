// Benchmark of nb_synth: a stereo sequence rendered and written (PNG images + depth) at the training
// size and at KITTI's size, and rendering alone, in frames/s (a frame = left + right + depth). CPU time
// per frame is printed too: on a shared machine wall time depends on the other load, CPU time much less.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <sys/resource.h>

#include "nb/app/app.h"
#include "nb/base/parallel_for.h"
#include "nb/synth/synth_scene.h"
#include "nb/synth/synth_writer.h"

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double render_only(const nb::synth::SynthOptions& o, int frames) {
  const nb::synth::SynthScene scene(o);
  const auto t0 = std::chrono::steady_clock::now();
  nb::parallel_for(
      static_cast<size_t>(frames),
      [&](size_t f) {
        cv::Mat bgr, depth;
        scene.render(f, 2, bgr, &depth);
        scene.render(f, 3, bgr);
      },
      o.threads);
  return frames / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("nb_synth benchmark: frames/s of stereo rendering and writing");
  int frames = 2000, big_frames = 100;
  std::string out = (std::filesystem::temp_directory_path() / "nb_bench_synth").string();
  cli.add_option("--frames", frames, "Frames at 416x128");
  cli.add_option("--big-frames", big_frames, "Frames at 1241x376");
  cli.add_option("--out", out, "Scratch folder (removed afterwards)");
  return nb::run_app(cli, argc, argv, [&]() {
    std::printf(
        "| size | antialias | frames | threads | write s | written frames/s | CPU ms/frame | render-only frames/s |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const auto& [w, h, n] : {std::tuple{416, 128, frames}, std::tuple{1241, 376, big_frames}}) {
      for (bool aa : {true, false}) {
        nb::synth::SynthOptions o;
        o.width = w;
        o.height = h;
        o.frames = n;
        o.seed = 1;
        o.antialias = aa;
        o.threads = nb::app_threads();
        std::filesystem::remove_all(out);
        const double cpu0 = cpu_seconds();
        const nb::synth::SequenceInfo info = nb::synth::generate_sequence(o, out, "00");
        const double cpu_ms = 1000 * (cpu_seconds() - cpu0) / n;
        const double render_fps = render_only(o, std::min(n, 200));
        std::printf("| %dx%d | %s | %d | %d | %.1f | %.1f | %.1f | %.1f |\n", w, h, aa ? "yes" : "no", n, o.threads,
                    info.seconds, n / info.seconds, cpu_ms, render_fps);
        std::fflush(stdout);
      }
    }
    std::filesystem::remove_all(out);
    return 0;
  });
}
