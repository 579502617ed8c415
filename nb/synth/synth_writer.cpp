#include "nb/synth/synth_writer.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <ostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"
#include "nb/base/seconds_since.h"
#include "nb/data/depth_png.h"
#include "nb/data/kitti_sequence.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"
#include "nb/io/pose_io.h"
#include "nb/synth/synth_scene.h"

namespace nb::synth {
namespace fs = std::filesystem;

namespace {

// Fast settings (level 1, run-length strategy): encoding is a fifth of the time per frame otherwise.
void write_png(const std::string& path, const cv::Mat& image) {
  write_path_atomic(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, image,
                     {cv::IMWRITE_PNG_COMPRESSION, 1, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE}))
      fail("cannot write image ", path);
  });
}

cv::Mat to_grey(const cv::Mat& bgr) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

std::string frame_name(size_t frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu.png", frame);
  return name;
}

}  // namespace

SequenceInfo generate_sequence(const SynthOptions& options, const std::string& root, const std::string& seq,
                               const LoopCriteria& loops) {
  const auto start = std::chrono::steady_clock::now();
  const SynthScene scene(options);
  const fs::path dir = kitti_sequence_dir(root, seq);
  create_output_dir((dir / "image_2").string());

  write_kitti_calib((dir / "calib.txt").string(), scene.rig().calib());
  write_file_atomic((dir / "times.txt").string(), [&](std::ostream& os) {
    os << std::scientific << std::setprecision(6);
    for (size_t f = 0; f < scene.frames(); ++f) os << f * 0.1 << '\n';
  });
  const std::vector<Pose> poses = scene.kitti_poses();
  write_kitti_poses(kitti_pose_path(root, seq), poses);
  const std::vector<LoopPair> same = find_loop_pairs(poses, loops, false),
                              opposite = find_loop_pairs(poses, loops, true);
  write_loop_pairs((fs::path(root) / "loops" / (seq + ".txt")).string(), same);
  write_loop_pairs((fs::path(root) / "loops" / (seq + "_opposite.txt")).string(), opposite);

  // Frames in parallel, each on one thread: rows are too few at 416x128 to split well.
  parallel_for(
      scene.frames(),
      [&](size_t f) {
        cv::Mat bgr, depth;
        scene.render(f, 2, bgr, options.write_depth ? &depth : nullptr);
        write_png((dir / "image_2" / frame_name(f)).string(), bgr);
        if (options.write_grey) write_png((dir / "image_0" / frame_name(f)).string(), to_grey(bgr));
        if (options.write_depth) write_png((dir / "depth_2" / frame_name(f)).string(), depth_to_png16(depth));
        if (options.write_right) {
          scene.render(f, 3, bgr);
          write_png((dir / "image_3" / frame_name(f)).string(), bgr);
          if (options.write_grey) write_png((dir / "image_1" / frame_name(f)).string(), to_grey(bgr));
        }
      },
      options.threads);

  SequenceInfo info;
  info.frames = scene.frames();
  info.length_m = se3::path_length_m(poses);
  info.loop_pairs = same.size();
  info.opposite_pairs = opposite.size();
  info.seconds = seconds_since(start);
  return info;
}

}  // namespace nb::synth
