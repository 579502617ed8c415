// Benchmark: KITTI metrics (7-DoF alignment) over all of 00-10 against perturbed ground truth.
// Usage: bench_eval [shared-data-dir]
#include <chrono>
#include <cstdio>
#include <string>

#include "nb/eval/odometry_metrics.h"
#include "nb/io/pose_io.h"

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : NB_SHARED_DATA_DEFAULT;
  using clock = std::chrono::steady_clock;
  std::printf("%-4s %7s %9s %11s %11s\n", "seq", "frames", "segments", "read (ms)", "eval (ms)");
  double total_read = 0, total_eval = 0;
  size_t total_frames = 0;
  for (int s = 0; s <= 10; ++s) {
    char name[16];
    std::snprintf(name, sizeof(name), "%02d", s);
    const auto t0 = clock::now();
    const auto gt = nb::read_kitti_poses(data + "/kitti/poses/" + name + ".txt");
    const auto t1 = clock::now();
    std::vector<nb::Pose> est = gt;  // 2% scale error
    for (auto& T : est) T.translation() *= 1.02;
    nb::MetricOptions o;
    o.align = nb::Alignment::seven_dof;
    const nb::OdometryMetrics m = nb::evaluate_odometry(gt, est, o);
    const auto t2 = clock::now();
    const double read_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    const double eval_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    std::printf("%-4s %7zu %9zu %11.1f %11.1f\n", name, gt.size(), m.segments.size(), read_ms, eval_ms);
    total_read += read_ms;
    total_eval += eval_ms;
    total_frames += gt.size();
  }
  std::printf("%-4s %7zu %9s %11.1f %11.1f\n", "all", total_frames, "", total_read, total_eval);
  return 0;
}
