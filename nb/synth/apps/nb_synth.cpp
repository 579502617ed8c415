// nb_synth: renders a synthetic stereo driving sequence in KITTI odometry layout (see synth_writer.h).
#include <CLI/CLI.hpp>
#include <iostream>

#include "nb/app/app.h"
#include "nb/synth/synth_writer.h"

int main(int argc, char** argv) {
  CLI::App cli("Synthetic stereo driving sequence in KITTI odometry layout (images, calib, poses, depth, loops)");
  nb::synth::SynthOptions o;
  nb::LoopCriteria loops;
  std::string out, seq = "00", route = "loop";
  bool no_aa = false, no_right = false, no_depth = false, grey = false;
  cli.add_option("--out", out, "Dataset root (sequences/, poses/ and loops/ are written below it)")->required();
  // A name, not a path: the sequence is written to OUT/sequences/SEQ and nowhere else.
  const CLI::Validator sequence_name(
      [](const std::string& name) {
        const bool ok = !name.empty() && name.size() <= 64 &&
                        name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") ==
                            std::string::npos;
        return ok ? std::string() : "'" + name + "' is not a sequence name (letters, digits, _ and -)";
      },
      "NAME");
  cli.add_option("--seq", seq, "Sequence name, e.g. 00")->check(sequence_name);
  // 200 k frames at 10 Hz is 5.5 hours of driving, ~44 times KITTI 00.
  cli.add_option("--frames", o.frames, "Frames at 10 Hz")->check(CLI::Range(1, 200000));
  cli.add_option("--width", o.width, "Image width")->check(CLI::Range(8, 8192));
  cli.add_option("--height", o.height, "Image height")->check(CLI::Range(8, 8192));
  cli.add_option("--seed", o.seed, "Seed of town, route and noise");
  cli.add_option("--route", route, "loop (revisits streets, both directions) or open (never revisits)")
      ->check(CLI::IsMember({"loop", "open"}));
  cli.add_option("--min-speed", o.min_speed, "Lowest speed (m/s)")->check(CLI::PositiveNumber);
  cli.add_option("--max-speed", o.max_speed, "Highest speed (m/s)")->check(CLI::PositiveNumber);
  cli.add_flag("--no-antialias", no_aa, "One ray per pixel instead of five (faster, aliased)");
  cli.add_option("--exposure", o.exposure, "Slow gain drift amplitude, 0.2 = +-20 %")->check(CLI::Range(0.0, 0.9));
  cli.add_option("--noise", o.noise, "Gaussian sensor noise std (8-bit levels)")->check(CLI::Range(0.0, 50.0));
  cli.add_option("--vignetting", o.vignetting, "Brightness loss in the corners, 0.3 = 30 %")
      ->check(CLI::Range(0.0, 0.9));
  cli.add_option("--moving", o.moving_objects, "Cars driving through the town")->check(CLI::NonNegativeNumber);
  cli.add_flag("--no-right", no_right, "Do not write image_3");
  cli.add_flag("--no-depth", no_depth, "Do not write depth_2");
  cli.add_flag("--grey", grey, "Also write image_0 / image_1, grey copies of image_2 / image_3");
  cli.add_option("--loop-distance", loops.max_distance, "Ground-truth loops: camera centres within this (m)");
  cli.add_option("--loop-angle", loops.max_angle_deg, "Ground-truth loops: optical axes within this (deg)");
  cli.add_option("--loop-gap", loops.min_gap, "Ground-truth loops: at least this many frames apart");
  return nb::run_app(cli, argc, argv, [&]() {
    o.route = nb::synth::parse_route_kind(route);
    o.antialias = !no_aa;
    o.write_right = !no_right;
    o.write_depth = !no_depth;
    o.write_grey = grey;
    o.threads = nb::app_threads();
    const nb::synth::SequenceInfo info = nb::synth::generate_sequence(o, out, seq, loops);
    std::cout << "sequence " << seq << ": " << info.frames << " frames " << o.width << "x" << o.height << ", "
              << info.length_m << " m, " << info.loop_pairs << " loop pairs, " << info.opposite_pairs
              << " opposite-direction pairs, " << info.seconds << " s (" << info.frames / info.seconds
              << " frames/s)\n";
    return 0;
  });
}
