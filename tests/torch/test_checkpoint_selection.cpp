// data.select_sequences: the kept checkpoint best/ holds the nets of the validation with the lowest mean
// t_err on the selection split, through a resume; its score is what those nets give when scored again.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "nb/base/error.h"
#include "nb/synth/synth_writer.h"
#include "support/error_message.h"
#include "support/test_data.h"
#include "support/tiny_train_config.h"
#include "train/checkpoint.h"
#include "train/checkpoint_selection.h"
#include "train/train_config.h"
#include "train/trainer.h"

namespace {

nb::SequenceValidation scored(const std::string& name, double t_err_pct) {
  nb::SequenceValidation v;
  v.sequence = name;
  v.none.t_err_pct = t_err_pct;
  return v;
}

// The validated t_err of `sequence` per step, read from log.jsonl.
std::map<long long, double> logged_t_err(const std::string& out_dir, const std::string& sequence) {
  std::map<long long, double> t_err;
  std::ifstream in(out_dir + "/log.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j["type"] == "val" && j["sequence"] == sequence)
      t_err[j["step"].get<long long>()] = j["t_err_pct"].get<double>();
  }
  return t_err;
}

long long argmin_step(const std::map<long long, double>& t_err) {
  auto best = t_err.begin();
  for (auto it = t_err.begin(); it != t_err.end(); ++it)
    if (it->second < best->second) best = it;
  return best->first;
}

// Each "select" line of log.jsonl names as kept the lowest validated t_err of `sequence` up to its step.
void expect_running_minimum(const std::string& out_dir, const std::string& sequence) {
  const auto t_err = logged_t_err(out_dir, sequence);
  std::ifstream in(out_dir + "/log.jsonl");
  int lines = 0;
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j["type"] != "select") continue;
    ++lines;
    const long long step = j["step"].get<long long>();
    std::map<long long, double> so_far(t_err.begin(), t_err.upper_bound(step));
    EXPECT_EQ(j["best_step"].get<long long>(), argmin_step(so_far)) << "step " << step;
    EXPECT_DOUBLE_EQ(j["best_t_err_pct"].get<double>(), so_far.at(argmin_step(so_far))) << "step " << step;
  }
  EXPECT_EQ(lines, static_cast<int>(t_err.size()));
}

}  // namespace

TEST(CheckpointSelection, MeanOverTheSplitLowestKeptTiesKeepTheEarlierNamesSorted) {
  const std::string dir = nb::test::temp_dir("selection_unit");
  nb::CheckpointSelection s({"06", "05"}, dir, 0);
  EXPECT_EQ(s.best_step(), -1);
  EXPECT_EQ(s.names(), "05,06");
  EXPECT_EQ(nb::CheckpointSelection({"05"}, dir, 200).names(), "05, first 200 frames");
  EXPECT_DOUBLE_EQ(s.score({scored("10", 1.0), scored("05", 10.0), scored("06", 20.0)}),
                   15.0);  // 10 is not in the split
  EXPECT_THROW(s.score({scored("05", 10.0)}), nb::Error);
  EXPECT_TRUE(s.offer(100, 15.0));
  EXPECT_FALSE(s.offer(200, 15.0));
  EXPECT_FALSE(s.offer(300, std::nan("")));
  EXPECT_TRUE(s.offer(400, 12.5));
  EXPECT_FALSE(s.offer(500, 13.0));
  EXPECT_EQ(s.best_step(), 400);
  EXPECT_DOUBLE_EQ(s.best_score(), 12.5);
}

// restore() keeps best/'s figure only when it was chosen on the same split (and frames) and not after the
// step a run resumes from; otherwise the next validation replaces it.
TEST(CheckpointSelection, RestoreKeepsOnlyAMatchingEarlierChoice) {
  const std::string dir = nb::test::temp_dir("selection_restore");
  const nb::TrainConfig c = nb::test::tiny_train_config(dir);
  nb::DepthNet depth(c.depth);
  nb::PoseNet pose(c.pose);
  torch::optim::Adam adam(nb::optimiser_groups(depth, pose), torch::optim::AdamOptions(1e-3));
  nb::TrainState kept;
  kept.step = 40;
  kept.selection_t_err_pct = 12.5;
  kept.selection_sequences = "05,06";
  std::filesystem::create_directories(nb::best_checkpoint_dir(dir));
  nb::save_checkpoint(nb::best_checkpoint_dir(dir), depth, pose, adam, kept, nb::train_config_to_yaml(c));
  const auto restored = [&](std::vector<std::string> split, int max_frames, long long resumed_step) {
    nb::CheckpointSelection s(std::move(split), dir, max_frames);
    s.restore(resumed_step);
    return std::pair{s.best_step(), s.best_score()};
  };
  EXPECT_EQ(restored({"06", "05"}, 0, 40), (std::pair{40LL, 12.5}));  // the same split in another order
  EXPECT_EQ(restored({"05"}, 0, 40).first, -1);                       // another split
  EXPECT_EQ(restored({"05", "06"}, 200, 40).first, -1);               // scored on fewer frames
  EXPECT_EQ(restored({"05", "06"}, 0, 39).first, -1);                 // after the resumed step
}

TEST(CheckpointSelection, KeptNetsAreTheBestValidationsThroughAResume) {
  const std::string dir = nb::test::temp_dir("selection_training");
  nb::TrainConfig c = nb::test::tiny_train_config(dir);
  nb::synth::SynthOptions route;  // a selection route of more than 100 m (the tiny sequence has ~30)
  route.width = 128;
  route.height = 64;
  route.frames = 200;
  route.seed = 2;
  route.threads = 2;
  nb::synth::generate_sequence(route, c.data.root, "01");

  c.val_sequences.clear();
  c.select_sequences = {"01"};
  c.max_steps = 6;
  c.validate_every = 2;
  c.depth_eval_frames = 0;
  const nb::TrainResult r = nb::train(c, false);
  auto t_err = logged_t_err(c.out_dir, "01");
  ASSERT_EQ(t_err.size(), 3u);  // steps 2, 4, 6
  const std::string best = nb::best_checkpoint_dir(c.out_dir);
  EXPECT_EQ(r.best_step, argmin_step(t_err));
  EXPECT_DOUBLE_EQ(r.best_t_err_pct, t_err.at(r.best_step));
  expect_running_minimum(c.out_dir, "01");
  const nb::TrainState kept = nb::read_checkpoint_state(best);
  EXPECT_EQ(kept.step, r.best_step);
  EXPECT_EQ(kept.selection_sequences, "01");
  EXPECT_DOUBLE_EQ(kept.selection_t_err_pct, t_err.at(r.best_step));
  // The kept nets, scored again, give the logged figure of their step: they are that step's nets.
  nb::TrainConfig again = c;
  again.out_dir = best;
  const auto v = nb::validate_checkpoint(again);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].none.t_err_pct, t_err.at(r.best_step), 1e-9 * t_err.at(r.best_step));

  // Resumed for two steps at 100x the lr, which makes the nets worse: the kept score is read back from
  // best/, so the validation at step 8 does not replace it and best/ still holds the nets of before.
  nb::TrainConfig more = c;
  more.max_steps = 8;
  more.lr = 100 * c.lr;
  const nb::TrainResult r2 = nb::train(more, true);
  t_err = logged_t_err(c.out_dir, "01");
  ASSERT_EQ(t_err.size(), 4u);  // steps 2 ... 8
  EXPECT_GT(t_err.at(8), t_err.at(r.best_step));
  expect_running_minimum(c.out_dir, "01");
  EXPECT_EQ(r2.best_step, r.best_step);
  EXPECT_EQ(nb::read_checkpoint_state(best).step, r.best_step);
  EXPECT_NEAR(nb::validate_checkpoint(again)[0].none.t_err_pct, t_err.at(r.best_step), 1e-9 * t_err.at(r.best_step));

  // A fresh run refused at start-up (a selection route of ~30 m, under the metric's 100 m) names the
  // route and keeps the earlier run's best/ and log; one that trains removes best/ when it first saves,
  // and its log.jsonl holds its own lines only (no validation: max_steps 1, none selected).
  nb::TrainConfig short_route = c;
  short_route.select_sequences = {"00"};
  short_route.train_sequences = {"01"};
  EXPECT_NE(
      nb::test::error_message([&] { nb::train(short_route, false); }).find("data.select_sequences: sequence 00 has"),
      std::string::npos);
  EXPECT_EQ(nb::read_checkpoint_state(best).step, r.best_step);
  EXPECT_EQ(logged_t_err(c.out_dir, "01").size(), 4u);
  c.select_sequences.clear();
  c.max_steps = 1;
  nb::train(c, false);
  EXPECT_FALSE(std::filesystem::exists(best));
  EXPECT_TRUE(logged_t_err(c.out_dir, "01").empty());
  std::ifstream log(c.out_dir + "/log.jsonl");
  int lines = 0;
  for (std::string line; std::getline(log, line); ++lines)
    EXPECT_LE(nlohmann::json::parse(line)["step"].get<long long>(), 1);
  EXPECT_GT(lines, 0);
}
