// The weight average (train/weight_average.h, optim.ema_decay): the recursion against its closed form,
// the checkpoint's two sets of nets, and a training run with it that trains as one without and scores
// (and resumes) with the averaged nets.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "support/test_data.h"
#include "support/tiny_train_config.h"
#include "train/checkpoint.h"
#include "train/trainer.h"
#include "train/weight_average.h"

namespace {

nb::DepthNetOptions small_depth() {
  nb::DepthNetOptions o;
  o.encoder_depth = 18;
  o.scales = 1;
  return o;
}

void fill(torch::nn::Module& net, double value) {
  torch::NoGradGuard no_grad;
  for (auto& p : net.parameters()) p.fill_(value);
}

// Whether every parameter and buffer of `a` equals `b`'s exactly.
bool same_weights(torch::nn::Module& a, torch::nn::Module& b) {
  const auto pa = a.parameters(), pb = b.parameters();
  const auto ba = a.buffers(), bb = b.buffers();
  if (pa.size() != pb.size() || ba.size() != bb.size()) return false;
  for (size_t i = 0; i < pa.size(); ++i)
    if (!torch::equal(pa[i], pb[i])) return false;
  for (size_t i = 0; i < ba.size(); ++i)
    if (!torch::equal(ba[i], bb[i])) return false;
  return true;
}

double first_weight(torch::nn::Module& net) { return net.parameters().front().flatten()[0].item<double>(); }

}  // namespace

TEST(WeightAverage, RecursionMatchesTheClosedFormAndLeavesTheRandomStream) {
  nb::DepthNet depth(small_depth());
  nb::PoseNet pose(nb::PoseNetOptions{});
  fill(*depth, 1.0);
  fill(*pose, 1.0);
  torch::manual_seed(5);
  const double expected_draw = torch::rand({1}).item<double>();
  torch::manual_seed(5);
  nb::WeightAverage average(depth, pose, torch::kCPU, 0.9);
  EXPECT_EQ(torch::rand({1}).item<double>(), expected_draw);  // building its nets drew nothing for the run
  EXPECT_TRUE(same_weights(*average.depth, *depth));
  EXPECT_TRUE(same_weights(*average.pose, *pose));

  // Weights w_k = k after step k: with d_k = min(0.9, (1 + k) / (10 + k)), a_k = d_k a_(k-1) + (1 - d_k) k.
  EXPECT_DOUBLE_EQ(average.decay_at(1), 2.0 / 11.0);
  EXPECT_DOUBLE_EQ(average.decay_at(80), 0.9);  // 81 / 90 = 0.9 from step 80 on
  EXPECT_DOUBLE_EQ(average.decay_at(1000), 0.9);
  double a = 1;
  for (long long k = 1; k <= 100; ++k) {
    fill(*depth, static_cast<double>(k));
    fill(*pose, static_cast<double>(k));
    average.update(depth, pose, k);
    const double d = std::min(0.9, (1.0 + k) / (10.0 + k));
    a = d * a + (1 - d) * static_cast<double>(k);
  }
  // Once the decay is constant the average lags a linear ramp by d / (1 - d) = 9 steps.
  EXPECT_NEAR(a, 100 - 9, 0.5);
  EXPECT_NEAR(first_weight(*average.depth), a, 1e-4 * a);  // float32 weights
  EXPECT_NEAR(first_weight(*average.pose), a, 1e-4 * a);
  // Batch-norm statistics are averaged; the batch count (an integer) is copied.
  for (const auto& b : average.depth->named_buffers())
    if (b.key().find("num_batches_tracked") != std::string::npos) {
      EXPECT_EQ(b.value().item<int64_t>(), depth->named_buffers()[b.key()].item<int64_t>());
      break;
    }
}

TEST(WeightAverage, CheckpointScoresTheAverageAndResumesTheTrainedNets) {
  const std::string dir = nb::test::temp_dir("weight_average_checkpoint");
  nb::DepthNet depth(small_depth());
  nb::PoseNet pose(nb::PoseNetOptions{});
  torch::optim::Adam adam(nb::optimiser_groups(depth, pose), torch::optim::AdamOptions(1e-3));
  nb::WeightAverage average(depth, pose, torch::kCPU, 0.5);
  fill(*depth, 2.0);
  fill(*pose, 2.0);
  average.update(depth, pose, 1000);  // 0.5 * w_0 + 0.5 * 2
  ASSERT_FALSE(same_weights(*average.depth, *depth));
  nb::save_checkpoint(dir, depth, pose, adam, {7}, YAML::Load("{a: 1}"), &average);

  nb::DepthNet scored_depth(small_depth()), trained_depth(small_depth());
  nb::PoseNet scored_pose(nb::PoseNetOptions{}), trained_pose(nb::PoseNetOptions{});
  EXPECT_EQ(nb::load_checkpoint_nets(dir, scored_depth, scored_pose).step, 7);
  EXPECT_TRUE(same_weights(*scored_depth, *average.depth));
  EXPECT_TRUE(same_weights(*scored_pose, *average.pose));
  torch::optim::Adam adam2(nb::optimiser_groups(trained_depth, trained_pose), torch::optim::AdamOptions(1e-3));
  nb::WeightAverage resumed(trained_depth, trained_pose, torch::kCPU, 0.5);
  EXPECT_EQ(nb::load_checkpoint(dir, trained_depth, trained_pose, adam2, &resumed).step, 7);
  EXPECT_TRUE(same_weights(*trained_depth, *depth));
  EXPECT_TRUE(same_weights(*trained_pose, *pose));
  EXPECT_TRUE(same_weights(*resumed.depth, *average.depth));

  // A checkpoint of a run without the average: a resume with one starts it from the trained nets.
  nb::save_checkpoint(dir, depth, pose, adam, {8}, YAML::Load("{a: 1}"));
  EXPECT_EQ(nb::load_checkpoint(dir, trained_depth, trained_pose, adam2, &resumed).step, 8);
  EXPECT_TRUE(same_weights(*resumed.depth, *depth));
  EXPECT_TRUE(same_weights(*resumed.pose, *pose));
}

TEST(WeightAverage, TrainingWithItTrainsAsWithoutAndScoresTheAverage) {
  const std::string dir = nb::test::temp_dir("weight_average_training");
  nb::TrainConfig plain = nb::test::tiny_train_config(dir);
  plain.max_steps = 4;
  plain.validate_every = 4;
  plain.depth_eval_frames = 0;
  plain.out_dir = dir + "/plain";
  nb::train(plain, false);

  nb::TrainConfig ema = plain;
  ema.ema_decay = 0.9;
  ema.out_dir = dir + "/ema";
  const nb::TrainResult r = nb::train(ema, false);
  // The trained nets (stored for a resume) are those of the run without the average, bit for bit.
  nb::DepthNet d_plain(plain.depth), d_trained(plain.depth), d_scored(plain.depth);
  nb::PoseNet p_plain(plain.pose), p_trained(plain.pose), p_scored(plain.pose);
  torch::optim::Adam adam(nb::optimiser_groups(d_trained, p_trained), torch::optim::AdamOptions(1e-3));
  nb::load_checkpoint_nets(plain.out_dir, d_plain, p_plain);
  nb::load_checkpoint(ema.out_dir, d_trained, p_trained, adam);
  EXPECT_TRUE(same_weights(*d_trained, *d_plain));
  EXPECT_TRUE(same_weights(*p_trained, *p_plain));
  nb::load_checkpoint_nets(ema.out_dir, d_scored, p_scored);
  EXPECT_FALSE(same_weights(*p_scored, *p_plain));
  // The validation during training scored the averaged nets: scoring the checkpoint again gives its
  // figure (ATE: the tiny route is too short for t_err), which the trained nets do not.
  ASSERT_EQ(r.validation.size(), 1u);
  const double ate = r.validation[0].none.ate_m;
  const auto again = nb::validate_checkpoint(ema);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_NEAR(again[0].none.ate_m, ate, 1e-9 * ate);
  EXPECT_GT(std::abs(nb::validate_checkpoint(plain)[0].none.ate_m - ate), 1e-4 * ate);

  // Two steps, then a resume for two more: the same averaged nets as the four steps at once.
  nb::TrainConfig half = ema;
  half.out_dir = dir + "/resumed";
  half.max_steps = 2;
  half.validate_every = 0;
  nb::train(half, false);
  half.max_steps = 4;
  nb::train(half, true);
  nb::DepthNet d_resumed(plain.depth);
  nb::PoseNet p_resumed(plain.pose);
  nb::load_checkpoint_nets(half.out_dir, d_resumed, p_resumed);
  EXPECT_TRUE(same_weights(*d_resumed, *d_scored));
  EXPECT_TRUE(same_weights(*p_resumed, *p_scored));
}
