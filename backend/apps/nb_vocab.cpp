// nb_vocab: trains an ORB vocabulary (hierarchical k-majority tree, TF-IDF) from the images of sequences
// and writes it in our binary format (or the DBoW2 / ORB-SLAM2 text format for a .txt output).
#include <CLI/CLI.hpp>
#include <chrono>
#include <iostream>

#include "backend/place_recognition/batch_extraction.h"
#include "backend/place_recognition/image_list.h"
#include "backend/place_recognition/loop_detector.h"
#include "backend/place_recognition/vocabulary_io.h"
#include "nb/app/app.h"
#include "nb/app/progress_bar.h"
#include "nb/io/path_checks.h"

int main(int argc, char** argv) {
  CLI::App cli("Train an ORB bag-of-words vocabulary (DBoW2-style k-majority tree) from image sequences");
  std::vector<std::string> sequences, overrides;
  std::string out, config, weighting = "tf_idf", scoring = "l1";
  int camera = 2, stride = 1, width = 0, height = 0;
  size_t max_images = 0;
  bool quiet = false;
  nb::place::VocabularyParams params;
  cli.add_option("--sequences", sequences, "Sequence folders (.../sequences/XX with image_<camera>/) or image folders")
      ->required();
  cli.add_option("--out", out, "Output vocabulary: .txt = DBoW2 text format, anything else = binary")->required();
  cli.add_option("--k", params.k, "Branching factor")->check(CLI::Range(2, 20));
  cli.add_option("--L", params.L, "Depth (at most k^L words)")->check(CLI::Range(1, 10));
  cli.add_option("--weighting", weighting, "tf_idf, tf, idf or binary");
  cli.add_option("--scoring", scoring, "l1, l2, chi_square, kl, bhattacharyya or dot");
  cli.add_option("--iterations", params.max_iterations, "k-majority iterations per node")->check(CLI::Range(1, 1000));
  cli.add_option("--seed", params.seed, "Seed of the k-means++ seeding");
  cli.add_option("--camera", camera, "Camera folder image_<camera>")->check(CLI::Range(0, 3));
  cli.add_option("--stride", stride, "Use every n-th image")->check(CLI::PositiveNumber);
  cli.add_option("--max-images", max_images, "At most this many images in all (0 = no limit; taken evenly)");
  cli.add_option("--width", width, "Resize images to this width before ORB (with --height)")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--height", height, "Resize images to this height")->check(CLI::NonNegativeNumber);
  cli.add_option("--config", config, "Loop detector YAML (configs/loops.yaml) whose orb: settings are used");
  cli.add_option("--set", overrides, "Override a config key, e.g. --set orb.features=500");
  cli.add_flag("--quiet", quiet, "No progress bars");
  return nb::run_app(cli, argc, argv, [&]() {
    using clock = std::chrono::steady_clock;
    params.weighting = nb::place::weighting_from_name(weighting);
    params.scoring = nb::place::scoring_from_name(scoring);
    params.threads = nb::app_threads();
    nb::place::LoopDetectorConfig cfg;
    if (!config.empty())
      cfg = nb::place::load_loop_detector_config(config, overrides);
    else if (!overrides.empty())
      nb::fail("--set needs --config");

    std::vector<std::string> paths;
    std::vector<nb::NamedPath> inputs{{"--config", config}};  // every image, also those --stride skips
    for (const std::string& dir : sequences) {
      const std::vector<std::string> images = nb::place::list_sequence_images(dir, camera);
      for (size_t i = 0; i < images.size(); i += static_cast<size_t>(stride)) paths.push_back(images[i]);
      for (const std::string& p : images) inputs.push_back({"an image of --sequences", p});
    }
    nb::check_outputs(inputs, {{"--out", out}});
    if (max_images > 0 && paths.size() > max_images) {
      std::vector<std::string> even;
      for (size_t i = 0; i < max_images; ++i) even.push_back(paths[i * paths.size() / max_images]);
      paths.swap(even);
    }
    const auto t0 = clock::now();
    nb::ProgressBar extract_bar("ORB       ", static_cast<long long>(paths.size()), 0, !quiet);
    const auto images =
        nb::place::extract_descriptors(paths, cfg.orb, nb::app_threads(), width, height,
                                       [&](size_t d, size_t) { extract_bar.update(static_cast<long long>(d)); });
    extract_bar.finish();
    size_t descriptors = 0;
    for (const auto& im : images) descriptors += im.size();
    const auto t1 = clock::now();
    nb::ProgressBar train_bar("k-majority %", 100, 0, !quiet);
    const nb::place::Vocabulary vocabulary = nb::place::Vocabulary::train(
        images, params, [&](double f) { train_bar.update(static_cast<long long>(f * 100)); });
    train_bar.finish();
    const auto t2 = clock::now();
    nb::place::save_vocabulary(out, vocabulary);
    const auto t3 = clock::now();
    const auto s = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::cout << "images " << paths.size() << ", descriptors " << descriptors << ", k " << params.k << ", L "
              << params.L << ", words " << vocabulary.num_words() << ", nodes " << vocabulary.num_nodes() << "\n"
              << "ORB " << s(t0, t1) << " s, training " << s(t1, t2) << " s, writing " << s(t2, t3) << " s -> " << out
              << "\n";
    return 0;
  });
}
