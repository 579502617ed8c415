// nb_loops: loop detection on one KITTI-layout sequence (ORB bag of words, islands, temporal consistency,
// geometric check); writes the accepted loops "i j score inliers" a line, i the earlier frame.
#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "backend/place_recognition/loop_detector.h"
#include "backend/place_recognition/loop_evaluation.h"
#include "backend/place_recognition/vocabulary_io.h"
#include "nb/app/app.h"
#include "nb/app/progress_bar.h"
#include "nb/base/seconds_since.h"
#include "nb/data/kitti_sequence.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"

int main(int argc, char** argv) {
  CLI::App cli("Loop detection on one sequence with an ORB vocabulary (DBoW2-style)");
  std::string sequence, vocab_path, config, out, decisions_path;
  std::vector<std::string> overrides;
  int camera = 2, width = 0, height = 0;
  bool use_depth = false, quiet = false, evaluate = false;
  cli.add_option("--sequence", sequence, "Sequence folder .../sequences/XX (times.txt, calib.txt, image_<camera>/)")
      ->required();
  cli.add_option("--vocab", vocab_path, "Vocabulary (nb_vocab binary or DBoW2/ORB-SLAM2 text)")->required();
  cli.add_option("--config", config, "Loop detector YAML (see configs/loops.yaml); built-in defaults otherwise");
  cli.add_option("--set", overrides, "Override a config key, e.g. --set min_consecutive=3");
  cli.add_option("--out", out, "Accepted loops, 'i j score inliers' a line")->required();
  cli.add_option("--decisions", decisions_path,
                 "Also write one line per frame: frame status candidate score consecutive inliers");
  cli.add_option("--camera", camera, "Camera (image_<camera>)")->check(CLI::Range(0, 3));
  cli.add_option("--width", width, "Resize images to this width (with --height; intrinsics follow)")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--height", height, "Resize images to this height")->check(CLI::NonNegativeNumber);
  cli.add_flag("--depth", use_depth, "Use depth_2/ (nb_synth) for a metric PnP check instead of the essential matrix");
  cli.add_flag("--evaluate", evaluate,
               "Print precision / recall against poses/XX.txt and loops/XX.txt (+ XX_opposite.txt) of the dataset");
  cli.add_flag("--quiet", quiet, "No progress bar");
  return nb::run_app(cli, argc, argv, [&]() {
    namespace fs = std::filesystem;
    const fs::path dir = fs::weakly_canonical(fs::path(sequence));
    if (dir.parent_path().filename() != "sequences") nb::fail(sequence, ": expected a folder .../sequences/XX");
    const std::string root = dir.parent_path().parent_path().string();
    const nb::KittiSequence seq(root, dir.filename().string());
    const std::vector<size_t> frames = seq.available_frames(camera);
    if (frames.empty()) nb::fail(seq.dir(), ": no images for camera ", camera);
    if (frames.back() >= seq.size())
      nb::fail(seq.image_path(camera, frames.back()), ": no timestamp (times.txt has ", seq.size(), " lines)");
    const std::string loops_dir = root + "/loops/" + seq.name();
    std::vector<nb::NamedPath> inputs{{"--vocab", vocab_path},
                                      {"--config", config},
                                      {"the sequence's times", seq.dir() + "/times.txt"},
                                      {"the sequence's calibration", seq.dir() + "/calib.txt"},
                                      {"the ground truth", nb::kitti_pose_path(root, seq.name())},
                                      {"the loop truth", loops_dir + ".txt"},
                                      {"the loop truth", loops_dir + "_opposite.txt"}};
    for (const size_t f : frames) {
      inputs.push_back({"an image of --sequence", seq.image_path(camera, f)});
      if (use_depth) inputs.push_back({"a depth map of --sequence", seq.depth_path(camera, f)});
    }
    nb::check_outputs(inputs, {{"--out", out}, {"--decisions", decisions_path}});
    nb::place::LoopDetectorConfig cfg;
    if (!config.empty())
      cfg = nb::place::load_loop_detector_config(config, overrides);
    else if (!overrides.empty())
      nb::fail("--set needs --config");
    const nb::place::Vocabulary vocabulary = nb::place::load_vocabulary(vocab_path);
    nb::place::LoopDetector detector(vocabulary, cfg, seq.camera(camera, width, height));

    std::vector<nb::place::Loop> loops;
    std::ostringstream decisions;
    nb::ProgressBar bar("loops", static_cast<long long>(frames.size()), 0, !quiet);
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t n = 0; n < frames.size(); ++n) {
      const size_t f = frames[n];
      const cv::Mat image = seq.image(camera, f, false, width, height);
      const cv::Mat depth =
          use_depth && seq.has_depth(camera, f) ? seq.depth(camera, f, image.cols, image.rows) : cv::Mat();
      const nb::place::FrameDecision d = detector.process(static_cast<int>(f), seq.times().at(f), image, depth);
      if (d.loop) loops.push_back(*d.loop);
      decisions << f << ' ' << nb::place::status_name(d.status) << ' ' << d.candidate << ' ' << d.score << ' '
                << d.consecutive << ' ' << d.inliers << '\n';
      bar.update(static_cast<long long>(n + 1));
    }
    bar.finish();
    const double seconds = nb::seconds_since(t0);
    nb::place::write_loops(out, loops);
    if (!decisions_path.empty())
      nb::write_file_atomic(decisions_path, [&](std::ostream& os) { os << decisions.str(); });
    std::cout << frames.size() << " frames, " << loops.size() << " loops accepted, " << 1000 * seconds / frames.size()
              << " ms/frame (including image reading) -> " << out << "\n";
    if (evaluate) {
      if (!seq.has_poses()) nb::fail(nb::kitti_pose_path(root, seq.name()), ": --evaluate needs ground-truth poses");
      const nb::LoopCriteria truth = nb::LoopCriteria::same_place();
      const nb::place::LoopScores sc =
          nb::place::evaluate_loops(loops, seq.poses(), nb::read_loop_pairs(loops_dir + ".txt"),
                                    nb::read_loop_pairs(loops_dir + "_opposite.txt", true), truth);
      std::cout << "precision " << sc.precision() << " (" << sc.true_positives << " of " << sc.accepted
                << " loops join cameras within " << truth.max_distance << " m), recall " << sc.recall() << " ("
                << sc.revisits_found << " of " << sc.revisits << " revisit frames), opposite-direction recall "
                << sc.opposite_recall() << " (" << sc.opposite_revisits_found << " of " << sc.opposite_revisits
                << ")\n";
    }
    return 0;
  });
}
