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
#include "support/test_data.h"
#include "support/tiny_train_config.h"
#include "train/checkpoint.h"
#include "train/checkpoint_selection.h"
#include "train/trainer.h"

namespace {

nb::SequenceValidation scored(const std::string& name, double t_err_pct) {
  nb::SequenceValidation v;
  v.sequence = name;
  v.raw.t_err_pct = t_err_pct;
  return v;
}

// The validated t_err of `sequence` per step, read from log.jsonl.
std::map<long long, double> logged_t_err(const std::string& out_dir, const std::string& sequence) {
  std::map<long long, double> t_err;
  std::ifstream in(out_dir + "/log.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j["type"] == "val" && j["sequence"] == sequence) t_err[j["step"].get<long long>()] = j["t_err_pct"].get<double>();
  }
  return t_err;
}

long long argmin_step(const std::map<long long, double>& t_err) {
  auto best = t_err.begin();
  for (auto it = t_err.begin(); it != t_err.end(); ++it)
    if (it->second < best->second) best = it;
  return best->first;
}

}  // namespace

TEST(CheckpointSelection, MeanOverTheSplitLowestKeptTiesKeepTheEarlier) {
  const std::string dir = nb::test::temp_dir("selection_unit");
  nb::CheckpointSelection s({"05", "06"}, dir);
  EXPECT_EQ(s.best_step(), -1);
  EXPECT_EQ(s.names(), "05,06");
  EXPECT_DOUBLE_EQ(s.score({scored("10", 1.0), scored("05", 10.0), scored("06", 20.0)}), 15.0);  // 10 is not in the split
  EXPECT_THROW(s.score({scored("05", 10.0)}), nb::Error);
  EXPECT_TRUE(s.offer(100, 15.0));
  EXPECT_FALSE(s.offer(200, 15.0));
  EXPECT_FALSE(s.offer(300, std::nan("")));
  EXPECT_TRUE(s.offer(400, 12.5));
  EXPECT_FALSE(s.offer(500, 13.0));
  EXPECT_EQ(s.best_step(), 400);
  EXPECT_DOUBLE_EQ(s.best_score(), 12.5);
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

  // Too short a route is refused before training, naming it.
  nb::TrainConfig short_route = c;
  short_route.select_sequences = {"00"};
  short_route.val_sequences.clear();
  try {
    nb::train(short_route, false);
    ADD_FAILURE() << "a 40-frame selection route was accepted";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("sequence 00"), std::string::npos) << e.what();
  }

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
  const nb::TrainState kept = nb::read_checkpoint_state(best);
  EXPECT_EQ(kept.step, r.best_step);
  EXPECT_EQ(kept.selection_sequences, "01");
  EXPECT_DOUBLE_EQ(kept.selection_t_err_pct, t_err.at(r.best_step));
  // The kept nets, scored again, give the logged figure of their step: they are that step's nets.
  nb::TrainConfig again = c;
  again.out_dir = best;
  const auto v = nb::validate_checkpoint(again);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].raw.t_err_pct, t_err.at(r.best_step), 1e-9 * t_err.at(r.best_step));

  // Resumed for two steps at 100x the lr, which makes the nets worse: the kept score is read back from
  // best/, so the validation at step 8 does not replace it and best/ still holds the nets of before.
  nb::TrainConfig more = c;
  more.max_steps = 8;
  more.lr = 100 * c.lr;
  const nb::TrainResult r2 = nb::train(more, true);
  t_err = logged_t_err(c.out_dir, "01");
  ASSERT_EQ(t_err.size(), 4u);  // steps 2 ... 8
  EXPECT_GT(t_err.at(8), t_err.at(r.best_step));
  EXPECT_EQ(r2.best_step, r.best_step);
  EXPECT_EQ(nb::read_checkpoint_state(best).step, r.best_step);
  EXPECT_NEAR(nb::validate_checkpoint(again)[0].raw.t_err_pct, t_err.at(r.best_step), 1e-9 * t_err.at(r.best_step));

  // A fresh run into the same out_dir removes the earlier run's best/ before it keeps its own.
  c.select_sequences.clear();
  c.max_steps = 1;
  nb::train(c, false);
  EXPECT_FALSE(std::filesystem::exists(best));
}
