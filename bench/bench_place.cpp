// bench_place: place recognition costs (vocabulary load and training, per-frame ORB + transform + query
// against a large database at two image sizes) and loop detection quality (precision / recall at several
// thresholds, same- and opposite-direction revisits) on a synthetic loop sequence with ground truth.
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "backend/place_recognition/loop_evaluation.h"
#include "backend/place_recognition/vocabulary_io.h"
#include "nb/app/app.h"
#include "nb/data/kitti_sequence.h"
#include "nb/io/pose_io.h"

namespace {

using clock_type = std::chrono::steady_clock;
double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}
// CPU time of the whole process (all threads) in ms: what a frame costs when the machine is not shared.
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Frame {
  int index;
  double time;
  nb::place::OrbFeatures features;
  std::vector<float> depth;
};

// Per-frame cost at one image size against a database of `db_size` entries made by cycling `db_frames`.
void time_queries(const char* label, const std::vector<cv::Mat>& images, const std::vector<Frame>& db_frames,
                  size_t db_size, const nb::place::Vocabulary& vocabulary, const nb::place::LoopDetectorConfig& cfg) {
  nb::place::Database db(vocabulary, cfg.direct_index_levels);
  std::vector<nb::place::BowVector> bows(db_frames.size());
  std::vector<nb::place::FeatureVector> directs(db_frames.size());
  for (size_t i = 0; i < db_frames.size(); ++i)
    vocabulary.transform(db_frames[i].features.descriptors, bows[i], directs[i], cfg.direct_index_levels);
  for (size_t i = 0; i < db_size; ++i) db.add(bows[i % bows.size()], directs[i % bows.size()]);
  const nb::place::OrbExtractor orb(cfg.orb);
  // Medians over the frames: the machine may be shared, and a median is robust to stalls.
  std::vector<double> t_orb, t_bow, t_query, t_total, t_cpu;
  size_t features = 0;
  const int reps = std::max<int>(1, static_cast<int>(100 / images.size()));
  for (int r = 0; r < reps; ++r)
    for (const cv::Mat& im : images) {
      const double c0 = cpu_ms();
      auto t0 = clock_type::now();
      const nb::place::OrbFeatures f = orb.extract(im);
      t_orb.push_back(ms_since(t0));
      t0 = clock_type::now();
      nb::place::BowVector bow;
      nb::place::FeatureVector direct;
      vocabulary.transform(f.descriptors, bow, direct, cfg.direct_index_levels);
      t_bow.push_back(ms_since(t0));
      t0 = clock_type::now();
      (void)db.query(bow, cfg.max_results);
      t_query.push_back(ms_since(t0));
      t_total.push_back(t_orb.back() + t_bow.back() + t_query.back());
      t_cpu.push_back(cpu_ms() - c0);
      features += f.descriptors.size();
    }
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf("%-10s %5dx%-4d %8zu %9.0f %8.2f %10.2f %8.2f %9.2f %9.2f %9.2f\n", label, images[0].cols, images[0].rows,
              db.size(), static_cast<double>(features) / t_total.size(), median(t_orb), median(t_bow), median(t_query),
              median(t_total), *std::min_element(t_total.begin(), t_total.end()), median(t_cpu));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("Place recognition benchmark: costs and loop detection precision / recall");
  std::string vocab_path, sequence, config, kitti = std::string(NB_SHARED_DATA_DEFAULT) + "/kitti";
  size_t db_size = 5000;
  int train_k = 10, train_L = 4, train_images = 200;
  bool use_depth = false, skip_quality = false;
  std::vector<std::string> overrides;
  nb::LoopCriteria truth = nb::LoopCriteria::same_place();
  cli.add_option("--vocab", vocab_path, "Vocabulary (nb_vocab binary or DBoW2 text)")->required();
  cli.add_option("--sequence", sequence, "Synthetic loop sequence .../sequences/XX (nb_synth: poses/, loops/)")
      ->required();
  cli.add_option("--config", config, "Loop detector YAML (configs/loops.yaml)");
  cli.add_option("--kitti", kitti, "KITTI root with real 1241x376 frames (sequences/00/image_0)");
  cli.add_option("--db-size", db_size, "Database entries for the per-frame cost");
  cli.add_option("--train-k", train_k, "k of the vocabulary trained for the training-time row");
  cli.add_option("--train-L", train_L, "L of that vocabulary");
  cli.add_option("--train-images", train_images, "Images of the sequence used for the training-time row");
  cli.add_option("--set", overrides, "Override a config key (needs --config), e.g. --set orb.features=500");
  cli.add_option("--true-distance", truth.max_distance, "A loop is true when the cameras are this close (m) ...");
  cli.add_option("--true-angle", truth.max_angle_deg, "... and their optical axes within this (deg)");
  cli.add_flag("--costs-only", skip_quality, "Skip the precision / recall table");
  cli.add_flag("--depth", use_depth, "Use depth_2/ for the PnP check in the quality table (else essential matrix)");
  return nb::run_app(cli, argc, argv, [&]() {
    namespace fs = std::filesystem;
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured
    const nb::place::LoopDetectorConfig cfg =
        config.empty() ? nb::place::LoopDetectorConfig() : nb::place::load_loop_detector_config(config, overrides);
    std::printf("threads %d, ORB %d features, %d levels\n\n", nb::app_threads(), cfg.orb.features, cfg.orb.levels);

    // --- vocabulary files ---
    auto t0 = clock_type::now();
    const nb::place::Vocabulary vocabulary = nb::place::load_vocabulary(vocab_path);
    const double load_ms = ms_since(t0);
    const std::string tmp = (fs::temp_directory_path() / ("bench_place_" + std::to_string(::getpid()))).string();
    fs::create_directories(tmp);
    nb::place::save_vocabulary_binary(tmp + "/v.bin", vocabulary);
    nb::place::save_dbow2_text(tmp + "/v.txt", vocabulary);
    t0 = clock_type::now();
    (void)nb::place::load_vocabulary_binary(tmp + "/v.bin");
    const double bin_ms = ms_since(t0);
    t0 = clock_type::now();
    (void)nb::place::load_dbow2_text(tmp + "/v.txt");
    const double txt_ms = ms_since(t0);
    std::printf("vocabulary %s: k %d, L %d, %zu words\n", vocab_path.c_str(), vocabulary.k(), vocabulary.L(),
                vocabulary.num_words());
    std::printf("%-22s %10s %12s\n", "load", "ms", "file MB");
    std::printf("%-22s %10.1f %12s\n", "as given", load_ms, "");
    std::printf("%-22s %10.1f %12.1f\n", "binary (nb)", bin_ms, fs::file_size(tmp + "/v.bin") / 1e6);
    std::printf("%-22s %10.1f %12.1f\n\n", "text (DBoW2)", txt_ms, fs::file_size(tmp + "/v.txt") / 1e6);

    // --- features of the loop sequence (cached for every configuration below) ---
    const fs::path dir = fs::weakly_canonical(fs::path(sequence));
    const std::string root = dir.parent_path().parent_path().string(), name = dir.filename().string();
    const nb::KittiSequence seq(root, name);
    const nb::place::OrbExtractor orb(cfg.orb);
    std::vector<Frame> frames;
    std::vector<cv::Mat> small_images;
    for (size_t f : seq.available_frames(2)) {
      const cv::Mat image = seq.image(2, f, false);
      if (small_images.size() < 100) small_images.push_back(image);
      Frame fr{static_cast<int>(f), seq.times().at(f), orb.extract(image), {}};
      if (use_depth) {
        const cv::Mat depth = seq.has_depth(2, f) ? seq.depth(2, f) : cv::Mat();
        for (const cv::KeyPoint& kp : fr.features.keypoints)
          fr.depth.push_back(depth.empty() ? 0.f : depth.at<float>(cvRound(kp.pt.y), cvRound(kp.pt.x)));
      }
      frames.push_back(std::move(fr));
    }

    // --- training time ---
    {
      std::vector<std::vector<nb::place::Descriptor>> images;
      size_t descriptors = 0;
      for (int i = 0; i < train_images && i < static_cast<int>(frames.size()); ++i) {
        images.push_back(
            frames[i * frames.size() / std::min<size_t>(train_images, frames.size())].features.descriptors);
        descriptors += images.back().size();
      }
      nb::place::VocabularyParams p;
      p.k = train_k, p.L = train_L, p.threads = nb::app_threads();
      t0 = clock_type::now();
      const nb::place::Vocabulary trained = nb::place::Vocabulary::train(images, p);
      std::printf("training: %zu images, %zu descriptors, k %d, L %d -> %zu words in %.2f s\n\n", images.size(),
                  descriptors, train_k, train_L, trained.num_words(), ms_since(t0) / 1000);
    }

    // --- per-frame cost ---
    std::printf(
        "per-frame cost: wall-clock medians, the fastest frame, and the median CPU time of the process\n"
        "(all threads; the cost on a machine that is not shared). Load average %.1f:\n",
        [] {
          double l[1] = {0};
          return getloadavg(l, 1) == 1 ? l[0] : 0.0;
        }());
    std::printf("%-10s %10s %8s %9s %8s %10s %8s %9s %9s %9s\n", "images", "size", "db", "features", "ORB ms", "BoW ms",
                "query ms", "total ms", "min ms", "CPU ms");
    time_queries("synthetic", small_images, frames, db_size, vocabulary, cfg);
    std::vector<cv::Mat> large;
    for (const char* p : {"/sequences/00/image_0/", "/sequences/06/image_0/"})
      if (fs::is_directory(kitti + p))
        for (const auto& e : fs::directory_iterator(kitti + p)) {
          cv::Mat im = cv::imread(e.path().string(), cv::IMREAD_GRAYSCALE);
          if (!im.empty()) cv::resize(im, im, cv::Size(1241, 376)), large.push_back(im);
        }
    if (!large.empty()) time_queries("KITTI", large, frames, db_size, vocabulary, cfg);
    std::printf("\n");

    // --- loop detection quality ---
    if (skip_quality) return 0;
    const std::vector<nb::Pose> poses = nb::read_kitti_poses(nb::kitti_pose_path(root, name));
    const auto same = nb::read_loop_pairs(root + "/loops/" + name + ".txt");
    const auto opposite = nb::read_loop_pairs(root + "/loops/" + name + "_opposite.txt", true);
    std::printf(
        "sequence %s: %zu frames, %zu same-direction pairs, %zu opposite-direction pairs; check %s\n"
        "true loop: cameras within %.1f m and %.0f deg (or %.1f m and >= %.0f deg, opposite)\n",
        dir.string().c_str(), frames.size(), same.size(), opposite.size(), use_depth ? "PnP (depth)" : "essential",
        truth.max_distance, truth.max_angle_deg, truth.opposite_max_distance, truth.opposite_min_angle_deg);
    std::printf("%6s %6s %5s %9s %5s %5s %10s %8s %10s %10s\n", "alpha", "consec", "geom", "accepted", "TP", "FP",
                "precision", "recall", "opp.recall", "ms/frame");
    for (bool geometric : {false, true})
      for (int consecutive : {1, 3, 6})
        for (double alpha : {0.1, 0.2, 0.3, 0.5}) {
          nb::place::LoopDetectorConfig c = cfg;
          c.min_normalised_score = alpha;
          c.min_consecutive = consecutive;
          c.geometric_check = geometric;
          nb::place::LoopDetector detector(vocabulary, c, seq.camera(2));
          std::vector<nb::place::Loop> loops;
          t0 = clock_type::now();
          for (const Frame& f : frames) {
            const nb::place::FrameDecision d = detector.process(f.index, f.time, f.features, f.depth);
            if (d.loop) loops.push_back(*d.loop);
          }
          const double per_frame = ms_since(t0) / frames.size();
          const nb::place::LoopScores s = nb::place::evaluate_loops(loops, poses, same, opposite, truth);
          std::printf("%6.2f %6d %5s %9d %5d %5d %10.3f %8.3f %10.3f %10.2f\n", alpha, consecutive,
                      geometric ? "yes" : "no", s.accepted, s.true_positives, s.false_positives, s.precision(),
                      s.recall(), s.opposite_recall(), per_frame);
        }
    fs::remove_all(tmp);
    return 0;
  });
}
