// nb_infer end to end, as a user runs it: a tiny-preset model trained on a synthetic open route, exported,
// then odometry + loop closing on a held-out synthetic looped route: loops found, the loop-closed ATE below
// the odometry's, every output written; and the errors that must come before any work.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "backend/place_recognition/descriptor_index.h"
#include "infer/exported_models.h"
#include "infer/frame_descriptors.h"
#include "nb/data/kitti_sequence.h"
#include "nb/eval/loop_truth.h"
#include "nb/torch/window_dataset.h"
#include "support/test_data.h"

namespace {

const std::string bin = NB_BINARY_DIR;

// Runs `cmd`, output to `log`; returns the exit code.
int run(const std::string& cmd, const std::string& log) {
  const int status = std::system((cmd + " > " + log + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Built once for all the test processes of a build (each ctest test is a process): the dataset (train 00
// open, held-out 09 looped), a vocabulary, the tiny model trained and exported. `dir`: this process's outputs.
struct Fixture {
  std::string dir, data, model, vocab, train;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    const std::vector<std::string> tools{bin + "/nb/nb_synth", bin + "/backend/nb_vocab", bin + "/train/nb_train",
                                         bin + "/train/nb_export"};
    const std::string shared = nb::test::shared_temp_dir("nb_infer_app", tools, [&](const std::string& d) {
      const std::string log = d + "/setup.log", data = d + "/data";
      const auto must = [&](const std::string& cmd) {
        if (run(cmd, log) != 0) throw std::runtime_error(cmd + " failed:\n" + slurp(log));
      };
      const std::string synth = bin + "/nb/nb_synth --out " + data + " --threads 2 ";
      must(synth + "--seq 00 --frames 120 --width 128 --height 64 --seed 11 --route open");
      must(synth + "--seq 09 --frames 300 --seed 6 --route loop --min-speed 8");
      must(bin + "/backend/nb_vocab --sequences " + data + "/sequences/09 --k 10 --L 4 --stride 3 --out " + d +
           "/vocab.bin");
      must(bin + "/train/nb_train " + std::string(NB_SOURCE_DIR) + "/configs/tiny.yaml --set data.root=" + data +
           " --set out_dir=" + d + "/train --set optim.max_steps=80");
      must(bin + "/train/nb_export --checkpoint " + d + "/train --out " + d + "/model");
    });
    return Fixture{nb::test::temp_dir("nb_infer_app"), shared + "/data", shared + "/model", shared + "/vocab.bin",
                   shared + "/train"};
  }();
  return f;
}

TEST(NbInferApp, LoopClosingOnAHeldOutLoopedRouteLowersTheAte) {
  const Fixture& f = fixture();
  const std::string out = f.dir + "/infer", log = f.dir + "/infer.log";
  // The paper's identity information: a net trained for 80 steps is far from the fixed default sigmas
  // (5 cm per window edge), against which the back-end rejects every loop as inconsistent.
  ASSERT_EQ(run(bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --vocab " + f.vocab +
                    " --online --information identity --out " + out,
                log),
            0)
      << slurp(log);
  for (const char* file : {"odometry.txt", "optimised.txt", "loops.txt", "graph.g2o", "metrics.json", "top_view.png"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + file)) << file;
  const auto m = nlohmann::json::parse(slurp(out + "/metrics.json"));
  EXPECT_GT(m.at("loops").at("accepted").get<int>(), 0) << slurp(log);
  EXPECT_EQ(m.at("loops").at("rejected").get<int>(), 0) << slurp(log);
  const double odometry_ate = m.at("odometry").at("none").at("ate_m"),
               optimised_ate = m.at("optimised").at("none").at("ate_m");
  EXPECT_LT(optimised_ate, odometry_ate) << slurp(log);
  EXPECT_EQ(m.at("optimised").at("7dof").at("align"), "7dof");
  EXPECT_EQ(m.at("online_solves").size(), m.at("loops").at("accepted").get<size_t>());
  EXPECT_GT(m.at("frames_per_s").get<double>(), 0);
}

// The pose refinement from the command line (tiny.yaml's export has none): stated in metrics.json, and the
// odometry it gives is another than the net alone's.
TEST(NbInferApp, RefinementFromTheCommandLineChangesTheOdometry) {
  const Fixture& f = fixture();
  const std::string common =
      bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --frames 30 ";
  ASSERT_EQ(run(common + "--out " + f.dir + "/net_alone", f.dir + "/net_alone.log"), 0)
      << slurp(f.dir + "/net_alone.log");
  ASSERT_EQ(
      run(common + "--refine-levels 1 0 --refine-iterations 5 --out " + f.dir + "/refined", f.dir + "/refined.log"), 0)
      << slurp(f.dir + "/refined.log");
  const auto alone = nlohmann::json::parse(slurp(f.dir + "/net_alone/metrics.json"));
  const auto refined = nlohmann::json::parse(slurp(f.dir + "/refined/metrics.json"));
  EXPECT_EQ(alone.at("pose_refinement"), "off");
  EXPECT_EQ(refined.at("pose_refinement"),
            "direct, levels 1 0, 5 iterations each, affine brightness, key-frame tracking every 4 frames, 1500 pixels");
  EXPECT_NE(slurp(f.dir + "/net_alone/odometry.txt"), slurp(f.dir + "/refined/odometry.txt"));
  EXPECT_NE(alone.at("odometry").at("none").at("ate_m"), refined.at("odometry").at("none").at("ate_m"));
  // --keyframes 0: every window pair aligned instead, another odometry.
  ASSERT_EQ(run(common + "--refine-levels 1 0 --refine-iterations 5 --keyframes 0 --out " + f.dir + "/windows",
                f.dir + "/windows.log"),
            0)
      << slurp(f.dir + "/windows.log");
  EXPECT_EQ(nlohmann::json::parse(slurp(f.dir + "/windows/metrics.json")).at("pose_refinement"),
            "direct, levels 1 0, 5 iterations each, affine brightness");
  EXPECT_NE(slurp(f.dir + "/windows/odometry.txt"), slurp(f.dir + "/refined/odometry.txt"));
  // A method without levels (the export has none) is refused by name, not run as off.
  ASSERT_EQ(run(common + "--refine adam --out " + f.dir + "/no_levels", f.dir + "/no_levels.log"), 1);
  EXPECT_NE(slurp(f.dir + "/no_levels.log").find("--refine adam: " + f.model + "'s export refines at no level"),
            std::string::npos)
      << slurp(f.dir + "/no_levels.log");
}

// --paper: the paper's inference in one flag (the pose net's edges, identity information, plain LM, online,
// crossed loop edges); it excludes the flags it sets.
TEST(NbInferApp, PaperRunsThePapersInference) {
  const Fixture& f = fixture();
  const std::string common = bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --vocab " +
                             f.vocab + " --paper ",
                    log = f.dir + "/paper.log";
  ASSERT_EQ(run(common + "--out " + f.dir + "/paper", log), 0) << slurp(log);
  const auto m = nlohmann::json::parse(slurp(f.dir + "/paper/metrics.json"));
  EXPECT_EQ(m.at("pose_refinement"), "off");
  EXPECT_EQ(m.at("online_solves").size(), m.at("loops").at("accepted").get<size_t>());
  EXPECT_NE(slurp(log).find("edge information identity"), std::string::npos) << slurp(log);
  EXPECT_NE(slurp(log).find("(crossed edges"), std::string::npos) << slurp(log);
  EXPECT_NE(run(common + "--robust huber --out " + f.dir + "/paper_huber", log), 0);
  EXPECT_NE(slurp(log).find("excludes"), std::string::npos) << slurp(log);
}

// --keyframe-graph: the key-frames alone are optimised (a quarter of the nodes), every frame still output; it
// needs key-frame tracking.
TEST(NbInferApp, KeyframeGraphOptimisesTheKeyframesAndOutputsEveryFrame) {
  const Fixture& f = fixture();
  const std::string common = bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --vocab " +
                             f.vocab + " --information identity --refine-levels 1 0 --refine-iterations 5 ";
  const std::string log = f.dir + "/kfg.log";
  ASSERT_EQ(run(common + "--keyframe-graph --online --out " + f.dir + "/kfg", log), 0) << slurp(log);
  EXPECT_NE(slurp(log).find("key-frame graph of 75 nodes and 74 edges (of 300 and 299)"), std::string::npos)
      << slurp(log);
  std::ifstream optimised(f.dir + "/kfg/optimised.txt");
  std::string line;
  int lines = 0;
  while (std::getline(optimised, line)) ++lines;
  EXPECT_EQ(lines, 300);
  EXPECT_EQ(run(bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --keyframe-graph --out " +
                    f.dir + "/kfg_off",
                log),
            1);
  EXPECT_NE(slurp(log).find("--keyframe-graph needs key-frame tracking"), std::string::npos) << slurp(log);
}

// The tiny model's place descriptor on the held-out loop route: for each revisit frame of the ground truth,
// the nearest earlier frame (50 frames back or more) shows the same place far more often than chance; and
// nb_infer --loops learned accepts only true loops, reported in metrics.json.
TEST(NbInferApp, LearnedPlaceRecognitionRanksRevisitsFirstAndItsLoopsAreTrue) {
  const Fixture& f = fixture();
  const c10::Device cpu(c10::kCPU);
  nb::ExportedModels models = nb::load_exported_models(f.model, cpu);
  const nb::KittiSequence seq(f.data, "09");
  const auto descriptors = nb::describe_frames(
      models.describe_function(), nb::sequence_tensors(seq, 2, seq.size(), models.width, models.height), cpu);
  ASSERT_EQ(descriptors.size(), seq.size());
  std::vector<size_t> revisits;
  for (const nb::LoopPair& p : nb::read_loop_pairs(f.data + "/loops/09.txt"))
    if (revisits.empty() || revisits.back() != p.j) revisits.push_back(p.j);
  ASSERT_GT(revisits.size(), 20u);
  int first_is_same_place = 0, random_is_same_place = 0;
  for (const size_t j : revisits) {
    nb::place::DescriptorIndex index(models.descriptor_size);
    for (size_t i = 0; i + 50 <= j; ++i) index.add(descriptors[i]);
    const auto same = [&](size_t i) {
      return nb::classify_loop(seq.poses(), i, j, nb::LoopCriteria::same_place()) == nb::LoopKind::same_direction;
    };
    first_is_same_place += same(index.query(descriptors[j], 1).front().id);
    random_is_same_place += same((j * 7919) % (j - 49));  // a fixed "random" earlier frame: the chance rate
  }
  const double n = static_cast<double>(revisits.size());
  EXPECT_GE(first_is_same_place / n, 0.8) << first_is_same_place << " of " << revisits.size();
  EXPECT_LE(random_is_same_place / n, 0.3) << "the route revisits too much for chance to be low";

  const std::string out = f.dir + "/learned", log = f.dir + "/learned.log";
  ASSERT_EQ(
      run(bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --loops learned --out " + out,
          log),
      0)
      << slurp(log);
  const auto metrics = nlohmann::json::parse(slurp(out + "/metrics.json"));
  const auto& place = metrics.at("place_recognition");
  EXPECT_EQ(place.at("recogniser"), "learned");
  EXPECT_GT(place.at("learned_loops").get<int>(), 0) << slurp(log);
  EXPECT_EQ(metrics.at("loops").at("accepted").get<int>(), place.at("learned_loops").get<int>()) << slurp(log);
  EXPECT_DOUBLE_EQ(place.at("precision").get<double>(), 1.0) << slurp(log);
  EXPECT_GT(place.at("ms_per_frame").at("learned_descriptors").get<double>(), 0.0);
  EXPECT_EQ(
      run(bin + "/infer/nb_infer --model " + f.model + " --data " + f.data + " --seq 09 --loops both --out " + out,
          log),
      1);
  EXPECT_NE(slurp(log).find("--loops both needs an ORB vocabulary (--vocab)"), std::string::npos) << slurp(log);
}

// nb_export lands as one unit: its files carry one export id (nb_infer refuses a pair from two exports), a
// link among its outputs is refused (the checkpoint it points at stays), temporaries of a killed export and
// the sigmas of the nets it replaces are removed.
TEST(NbExportApp, AnExportLandsAsOneUnit) {
  const Fixture& f = fixture();
  namespace fs = std::filesystem;
  const std::string exporter = bin + "/train/nb_export --checkpoint " + f.train + " --out ",
                    log = f.dir + "/export.log";
  const std::string a = f.dir + "/export_a", b = f.dir + "/export_b";
  ASSERT_EQ(run(exporter + a, log), 0) << slurp(log);
  fs::create_directories(b);
  std::ofstream(b + "/.tmp.99999.depth_net.pt") << "left by a killed export";
  std::ofstream(b + "/edge_sigmas.json") << "{}";
  ASSERT_EQ(run(exporter + b, log), 0) << slurp(log);
  EXPECT_FALSE(fs::exists(b + "/.tmp.99999.depth_net.pt"));
  EXPECT_FALSE(fs::exists(b + "/edge_sigmas.json"));
  EXPECT_NE(slurp(log).find("removed " + b + "/edge_sigmas.json"), std::string::npos) << slurp(log);
  fs::copy_file(a + "/pose_net.pt", b + "/pose_net.pt", fs::copy_options::overwrite_existing);
  const std::string infer = bin + "/infer/nb_infer --data " + f.data + " --seq 09 --frames 20 --model ";
  EXPECT_EQ(run(infer + b + " --out " + f.dir + "/mixed", log), 1);
  EXPECT_NE(slurp(log).find("the two files come from different exports"), std::string::npos) << slurp(log);
  EXPECT_EQ(run(infer + a + " --out " + f.dir + "/whole", log), 0) << slurp(log);

  const std::string linked = f.dir + "/export_linked", checkpoint = f.train + "/checkpoint.pt";
  fs::create_directories(linked);
  fs::create_symlink(checkpoint, linked + "/pose_net.pt");
  const std::string before = slurp(checkpoint);
  EXPECT_EQ(run(exporter + linked, log), 1);
  EXPECT_NE(slurp(log).find(linked + "/pose_net.pt: a link"), std::string::npos) << slurp(log);
  EXPECT_EQ(slurp(checkpoint), before);
}

TEST(NbInferApp, BadInputsAreNamedBeforeAnyWork) {
  const Fixture& f = fixture();
  const std::string infer = bin + "/infer/nb_infer --data " + f.data + " --seq 09 ", log = f.dir + "/bad.log";
  EXPECT_EQ(run(infer + "--model " + f.dir + "/nowhere", log), 1);
  EXPECT_NE(slurp(log).find("nowhere/pose_net.pt: exported model not found"), std::string::npos) << slurp(log);
  EXPECT_EQ(run(infer + "--model " + f.model + " --frames 100000", log), 1);
  EXPECT_NE(slurp(log).find("--frames 100000: sequence"), std::string::npos) << slurp(log);
  EXPECT_EQ(run(bin + "/infer/nb_infer --data " + f.data + " --seq 77 --model " + f.model, log), 1);
  EXPECT_NE(slurp(log).find("77"), std::string::npos) << slurp(log);
}

}  // namespace
