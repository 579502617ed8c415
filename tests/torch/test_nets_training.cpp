// Networks (published parameter counts, shapes, ranges), the training config (validation, --set,
// resolved round trip), the lr schedule, checkpoints, and a short training run that must learn.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <string>
#include <type_traits>

#include "nb/config/config_reader.h"
#include "nb/geometry/window_edges.h"
#include "nb/io/run_lock.h"
#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/torch/window_loader.h"
#include "support/test_data.h"
#include "support/tiny_train_config.h"
#include "train/checkpoint.h"
#include "train/train_config.h"
#include "train/trainer.h"

namespace {

int64_t count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

TEST(Nets, EncoderParameterCountsMatchTorchvisionResNets) {
  // torchvision resnet18 / resnet50 have 11,689,512 / 25,557,032 parameters, of which the fc layer
  // has 513,000 / 2,049,000; the encoder is the rest.
  nb::ResNetEncoder r18(18), r50(50);
  EXPECT_EQ(count(*r18), 11689512 - 513000);
  EXPECT_EQ(count(*r50), 25557032 - 2049000);
  EXPECT_EQ(r50->channels(), (std::vector<int64_t>{64, 256, 512, 1024, 2048}));
  EXPECT_THROW(nb::ResNetEncoder(20), nb::Error);
}

TEST(Nets, DepthNetScalesAndRange) {
  nb::DepthNetOptions o;
  o.encoder_depth = 18;
  o.scales = 4;
  nb::DepthNet net(o);
  const auto disps = net->forward(torch::rand({2, 3, 64, 96}));
  ASSERT_EQ(disps.size(), 4u);
  for (size_t s = 0; s < 4; ++s) {
    EXPECT_EQ(disps[s].sizes(), (std::vector<int64_t>{2, 1, 64 >> s, 96 >> s}));
    EXPECT_GT(disps[s].min().item<float>(), 0.f);
    EXPECT_LT(disps[s].max().item<float>(), 1.f);
  }
  EXPECT_NEAR(nb::disp_to_depth(torch::zeros({1}), 0.1, 100)[0].item<float>(), 100.f, 1e-3);
  EXPECT_NEAR(nb::disp_to_depth(torch::ones({1}), 0.1, 100)[0].item<float>(), 0.1f, 1e-6);
  const auto depths = torch::tensor({0.05, 0.1, 3.0, 100.0, 500.0}, torch::kFloat64);
  EXPECT_TRUE(
      torch::allclose(nb::disp_to_depth(nb::depth_to_disp(depths, 0.1, 100), 0.1, 100), depths.clamp(0.1, 100)));
  EXPECT_THROW(net->forward(torch::rand({1, 3, 60, 96})), nb::Error);
}

TEST(Nets, PoseNetGraphOutput) {
  EXPECT_EQ(nb::pose_edges(3), (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}}));
  nb::PoseNetOptions o;
  o.window = 3;
  nb::PoseNet net(o);
  const auto out = net->forward(torch::rand({2, 9, 128, 416}));
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{2, 6, 6}));
  EXPECT_LT(out.abs().max().item<float>(), 0.1f);  // x0.01 output scale: small initial motions
  EXPECT_THROW(net->forward(torch::rand({1, 6, 64, 64})), nb::Error);
}

// configs/synth_paper_pose_net.yaml's widths: the closed form of 7 stride-2 convs (kernels 7 5 3 3 3 3 3, bias),
// a 1x1 conv and the 1x1 pose head of 6 N(N-1) outputs, on 3N input channels, near the paper's ~168 k.
TEST(Nets, PaperSizePoseNetParameterCount) {
  const std::vector<int64_t> widths = {16, 32, 48, 64, 64, 64, 64}, kernels = {7, 5, 3, 3, 3, 3, 3};
  int64_t expected = 0, in = 9;
  for (size_t l = 0; l < widths.size(); ++l)
    expected += kernels[l] * kernels[l] * in * widths[l] + widths[l], in = widths[l];
  expected += in * in + in + in * 36 + 36;
  nb::PoseNetOptions o;
  o.window = 3;
  o.widths = widths;
  nb::PoseNet net(o);
  int64_t count = 0;
  for (const auto& p : net->parameters()) count += p.numel();
  EXPECT_EQ(count, expected);
  EXPECT_EQ(count, 178772);
  const auto configs = std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "configs";
  const YAML::Node preset = nb::load_yaml_file((configs / "synth_paper_pose_net.yaml").string());
  EXPECT_EQ(preset["model"]["pose_widths"].as<std::vector<int64_t>>(), widths);
}

// Mirror symmetry by construction: the prediction for the mirrored window is the mirrored prediction
// (tx, ry, rz negated), exactly, for any weights; without the option it is not.
TEST(Nets, MirrorSymmetricPoseNet) {
  const auto frames = torch::rand({2, 9, 64, 128});
  const auto sign = torch::tensor({-1.0f, 1.0f, 1.0f, 1.0f, -1.0f, -1.0f});
  for (const bool symmetric : {true, false}) {
    nb::PoseNetOptions o;
    o.mirror_symmetric = symmetric;
    o.rotation_scale = o.translation_scale = 1.0;
    torch::manual_seed(3);
    nb::PoseNet net(o);
    const auto out = net->forward(frames), mirrored = net->forward(frames.flip({3}));
    const double gap = (mirrored - out * sign).abs().max().item<double>();
    if (symmetric)
      EXPECT_LT(gap, 1e-6 * out.abs().max().item<double>() + 1e-7);
    else
      EXPECT_GT(gap, 1e-3 * out.abs().max().item<double>());
  }
}

const char* kTinyYaml = R"(
data: {root: /nonexistent, train_sequences: ["00"], width: 128, height: 64}
model: {encoder_depth: 18, scales: 2}
optim: {lr: 1.0e-3, epochs: 1}
)";

TEST(TrainConfig, UnknownKeysAndOverrides) {
  YAML::Node root = YAML::Load(kTinyYaml);
  const auto c = nb::read_train_config(root, "tiny.yaml");
  EXPECT_EQ(c.data.width, 128);
  EXPECT_EQ(c.depth.encoder_depth, 18);
  EXPECT_EQ(c.pose.window, 3);
  nb::apply_yaml_override(root, "optim.lr=2e-4");
  EXPECT_DOUBLE_EQ(nb::read_train_config(root, "tiny.yaml").lr, 2e-4);
  EXPECT_THROW(nb::apply_yaml_override(root, "optim.lrr=1"), nb::Error);

  YAML::Node typo = YAML::Load(kTinyYaml);
  typo["loss"]["smothness"] = 0.1;
  try {
    nb::read_train_config(typo, "tiny.yaml");
    FAIL() << "unknown key accepted";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("loss.smothness"), std::string::npos) << e.what();
  }
  YAML::Node bad = YAML::Load(kTinyYaml);
  bad["data"]["width"] = 100;
  EXPECT_THROW(nb::read_train_config(bad, "tiny.yaml"), nb::Error);

  const auto coarse_error = [](const char* levels, const char* ends) {
    YAML::Node n = YAML::Load(kTinyYaml);
    n["loss"]["coarse_to_fine"] = YAML::Load(levels);
    n["loss"]["coarse_to_fine_ends"] = YAML::Load(ends);
    try {
      nb::read_train_config(n, "tiny.yaml");
    } catch (const nb::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(coarse_error("[3, 2]", "[0.3, 1.0]"), "");
  EXPECT_NE(coarse_error("[3, 2]", "[0.3]").find("loss.coarse_to_fine_ends"), std::string::npos);
  EXPECT_NE(coarse_error("[3, 2]", "[0.5, 0.4]").find("must increase"), std::string::npos);
  EXPECT_NE(coarse_error("[6]", "[0.5]").find("loss.coarse_to_fine"), std::string::npos);
}

TEST(TrainConfig, ResolvedConfigReadsBackTheSame) {
  YAML::Node root = YAML::Load(kTinyYaml);
  const auto c = nb::read_train_config(root, "tiny.yaml");
  const YAML::Node resolved = YAML::Load(YAML::Dump(nb::train_config_to_yaml(c)));
  const auto c2 = nb::read_train_config(resolved, "resolved.yaml");
  EXPECT_EQ(YAML::Dump(nb::train_config_to_yaml(c2)), YAML::Dump(nb::train_config_to_yaml(c)));
  EXPECT_EQ(resolved["loss"]["ssim_weight"].as<double>(), 0.25);  // defaults are written out too
}

TEST(TrainConfig, LearningRateHalvedEveryFifth) {
  nb::TrainConfig c;
  c.lr = 1e-4;
  c.lr_halve_every = 0.2;
  EXPECT_DOUBLE_EQ(nb::scheduled_lr(c, 0, 1000), 1e-4);
  EXPECT_DOUBLE_EQ(nb::scheduled_lr(c, 199, 1000), 1e-4);
  EXPECT_DOUBLE_EQ(nb::scheduled_lr(c, 200, 1000), 5e-5);
  EXPECT_DOUBLE_EQ(nb::scheduled_lr(c, 999, 1000), 1e-4 / 16);
}

TEST(TrainConfig, CoarseToFineLevels) {
  nb::TrainConfig c;
  EXPECT_EQ(nb::scheduled_temporal_level(c, 0, 1000), 0);
  c.coarse_to_fine = {3, 2};
  c.coarse_to_fine_ends = {0.3, 0.8};
  EXPECT_EQ(nb::scheduled_temporal_level(c, 0, 1000), 3);
  EXPECT_EQ(nb::scheduled_temporal_level(c, 299, 1000), 3);
  EXPECT_EQ(nb::scheduled_temporal_level(c, 300, 1000), 2);
  EXPECT_EQ(nb::scheduled_temporal_level(c, 799, 1000), 2);
  EXPECT_EQ(nb::scheduled_temporal_level(c, 800, 1000), 0);
}

TEST(Checkpoint, RoundTripRestoresNetsOptimiserAndStep) {
  const std::string dir = nb::test::temp_dir("torch_checkpoint");
  nb::DepthNetOptions dopt;
  dopt.encoder_depth = 18;
  dopt.scales = 1;
  nb::DepthNet depth(dopt);
  nb::PoseNet pose(nb::PoseNetOptions{});
  std::vector<torch::Tensor> params = depth->parameters();
  for (const auto& p : pose->parameters()) params.push_back(p);
  torch::optim::Adam adam(params, torch::optim::AdamOptions(1e-3));
  const auto x = torch::rand({1, 3, 64, 64});
  (depth->forward(x)[0].mean() + pose->forward(torch::rand({1, 9, 64, 64})).mean()).backward();
  adam.step();
  nb::save_checkpoint(dir, depth, pose, adam, {42}, YAML::Load("{a: 1}"));
  ASSERT_TRUE(std::filesystem::exists(dir + "/config.yaml"));

  torch::manual_seed(99);
  nb::DepthNet depth2(dopt);
  nb::PoseNet pose2(nb::PoseNetOptions{});
  std::vector<torch::Tensor> params2 = depth2->parameters();
  for (const auto& p : pose2->parameters()) params2.push_back(p);
  torch::optim::Adam adam2(params2, torch::optim::AdamOptions(1e-3));
  depth->eval();
  depth2->eval();
  EXPECT_FALSE(torch::allclose(depth->forward(x)[0], depth2->forward(x)[0]));
  EXPECT_EQ(nb::load_checkpoint(dir, depth2, pose2, adam2).step, 42);
  EXPECT_TRUE(torch::allclose(depth->forward(x)[0], depth2->forward(x)[0]));
  EXPECT_EQ(adam2.state().size(), adam.state().size());
  EXPECT_THROW(nb::load_checkpoint_nets(dir + "/missing", depth2, pose2), nb::Error);

  // The trainer's two groups (depth net, pose net) take the one group of a checkpoint written before
  // optim.pose_lr_scale: the same moments on the same parameters.
  torch::optim::Adam grouped(nb::optimiser_groups(depth2, pose2), torch::optim::AdamOptions(1e-3));
  EXPECT_EQ(nb::load_checkpoint(dir, depth2, pose2, grouped).step, 42);
  ASSERT_EQ(grouped.state().size(), adam.state().size());
  const torch::Tensor p = pose->parameters().back();
  const torch::Tensor p2 = pose2->parameters().back();
  const auto moment = [](auto& a, const torch::Tensor& t) {  // generic: the key type below depends on it
    // The state's key is the parameter's TensorImpl: printed in libtorch 1.13, the pointer itself in 2.x.
    using Key = typename std::decay_t<decltype(a.state())>::key_type;
    Key key;
    if constexpr (std::is_same_v<Key, std::string>)
      key = c10::guts::to_string(t.unsafeGetTensorImpl());
    else
      key = t.unsafeGetTensorImpl();
    return static_cast<torch::optim::AdamParamState&>(*a.state().at(key)).exp_avg();
  };
  EXPECT_TRUE(torch::equal(moment(adam, p), moment(grouped, p2)));
}

// The largest change of any parameter between two copies of a net.
double largest_move(const torch::nn::Module& before, const torch::nn::Module& after) {
  double m = 0;
  const auto a = after.parameters();
  const auto b = before.parameters();
  for (size_t k = 0; k < a.size(); ++k) m = std::max(m, (a[k] - b[k]).abs().max().item<double>());
  return m;
}

}  // namespace

// configs/tiny.yaml on a small synthetic world: the loss must fall and the pose net's consecutive-frame
// translation error must drop well below the untrained net's (which predicts almost no motion).
TEST(Training, TinyRunReducesLossAndPoseError) {
  const std::string dir = nb::test::temp_dir("torch_tiny_train");
  const nb::TrainConfig c = nb::test::tiny_train_config(dir);

  // The untrained nets exactly as train() builds them (same seed).
  torch::manual_seed(c.seed);
  nb::DepthNet depth0(c.depth);
  nb::PoseNet pose0(c.pose);
  nb::ValidationInput in;
  in.width = c.data.width;
  in.height = c.data.height;
  in.window = c.data.window;
  in.depth_frames = 0;
  const nb::KittiSequence seq(c.data.root, "00");
  const auto before = nb::validate_sequence(depth0, pose0, seq, in);
  ASSERT_EQ(before.trajectory.size(), seq.size()) << "validation scores every frame, the last N - 2 included";
  // The objective on fixed windows (no jitter), batch-norm in batch-statistics mode for both nets.
  nb::WindowDatasetOptions data = c.data;
  data.sequences = {"00"};
  const nb::WindowDataset windows(data);
  const nb::WindowBatch fixed = nb::collate({windows.get(0), windows.get(10), windows.get(20), windows.get(30)});
  const auto fixed_loss = [&](nb::DepthNet& d, nb::PoseNet& p) {
    torch::NoGradGuard no_grad;
    d->train();
    p->train();
    const auto& f = fixed.frames;
    const int64_t B = f.size(0), N = f.size(1), H = f.size(3), W = f.size(4);
    return nb::window_loss(fixed, d->forward(f.view({B * N, 3, H, W})), p->forward(f.view({B, N * 3, H, W})), c.loss)
        .total.item<double>();
  };
  const double loss_before = fixed_loss(depth0, pose0);

  const nb::TrainResult r = nb::train(c, false);
  ASSERT_EQ(r.steps, c.max_steps);
  ASSERT_GE(r.losses.size(), 4u);
  ASSERT_EQ(r.validation.size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(dir + "/run/checkpoint.pt"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/run/config.yaml"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/run/log.jsonl"));
  nb::DepthNet depth1(c.depth);
  nb::PoseNet pose1(c.pose);
  nb::load_checkpoint_nets(c.out_dir, depth1, pose1);
  const double loss_after = fixed_loss(depth1, pose1);
  std::cerr << "objective on fixed windows before " << loss_before << ", after " << loss_after << "\n";
  EXPECT_LT(loss_after, 0.8 * loss_before);
  const auto& after = r.validation[0];
  std::cerr << "rpe_trans before " << before.none.rpe_trans_m << " m, after " << after.none.rpe_trans_m
            << " m (zero motion " << after.zero_motion.rpe_trans_m << " m)\n";
  EXPECT_LT(after.none.rpe_trans_m, 0.7 * before.none.rpe_trans_m);

  // --resume continues at the saved step: 6 more steps give one log interval, not 66 steps' worth.
  nb::TrainConfig more = c;
  more.max_steps = c.max_steps + 6;
  more.val_sequences.clear();
  const nb::TrainResult r2 = nb::train(more, true);
  EXPECT_EQ(r2.steps, more.max_steps);
  EXPECT_EQ(r2.losses.size(), 1u);
}

// optim.pose_lr_scale: Adam's first step moves every parameter with a non-zero gradient by lr * g / (|g| + eps),
// so the largest move is the group's lr: optim.lr in the depth net, pose_lr_scale times it in the pose net.
TEST(Training, PoseLrScaleGivesThePoseNetItsOwnStepSize) {
  nb::TrainConfig c = nb::test::tiny_train_config(nb::test::temp_dir("torch_pose_lr"));
  c.max_steps = 1;
  c.val_sequences.clear();
  c.lr = 1e-3;
  c.pose_lr_scale = 4;
  torch::manual_seed(c.seed);
  nb::DepthNet depth0(c.depth);
  nb::PoseNet pose0(c.pose);
  ASSERT_EQ(nb::train(c, false).steps, 1);
  nb::DepthNet depth1(c.depth);
  nb::PoseNet pose1(c.pose);
  nb::load_checkpoint_nets(c.out_dir, depth1, pose1);
  EXPECT_NEAR(largest_move(*depth0, *depth1), c.lr, 0.01 * c.lr);
  EXPECT_NEAR(largest_move(*pose0, *pose1), 4 * c.lr, 0.01 * 4 * c.lr);
}

// loss.temporal_starts: before it the pose net gets no gradient (the stereo term alone trains the depth
// net), so it does not move; at it, its first Adam step is a fresh one (lr, as above).
TEST(Training, TemporalStartsHoldsThePoseNetUntilItsStep) {
  nb::TrainConfig c = nb::test::tiny_train_config(nb::test::temp_dir("torch_temporal_starts"));
  c.val_sequences.clear();
  c.lr = 1e-3;
  c.temporal_starts = 0.5;
  EXPECT_FALSE(nb::temporal_started(c, 0, 2));
  EXPECT_TRUE(nb::temporal_started(c, 1, 2));
  torch::manual_seed(c.seed);
  nb::DepthNet depth0(c.depth);
  nb::PoseNet pose0(c.pose);
  for (long long steps : {1, 2}) {
    c.max_steps = steps;  // 1 step: all of it before 0.5; 2 steps: the second after it
    ASSERT_EQ(nb::train(c, false).steps, steps);
    nb::DepthNet depth1(c.depth);
    nb::PoseNet pose1(c.pose);
    nb::load_checkpoint_nets(c.out_dir, depth1, pose1);
    EXPECT_GT(largest_move(*depth0, *depth1), 0.5 * c.lr) << steps;
    if (steps == 1)
      EXPECT_EQ(largest_move(*pose0, *pose1), 0.0);
    else
      EXPECT_NEAR(largest_move(*pose0, *pose1), c.lr, 0.01 * c.lr);
    std::filesystem::remove_all(c.out_dir);
  }
}

// loss.distill alone (every other weight 0): the loss is the pose net's distance to its own edges refined by
// direct alignment (recomputed each step from its output), so its fall says the net moves toward what the
// refinement finds; the depth net, whose depth the targets only read, gets no gradient and does not move.
TEST(Training, DistillationMovesThePoseNetTowardItsRefinedEdges) {
  nb::TrainConfig c = nb::test::tiny_train_config(nb::test::temp_dir("torch_distill"));
  c.val_sequences.clear();
  c.loss.temporal = c.loss.stereo = c.loss.cycle = c.loss.smoothness = 0;
  c.distill = 1;
  c.refine.levels = {1, 0};
  c.max_steps = 40;
  torch::manual_seed(c.seed);
  nb::DepthNet depth0(c.depth);
  const nb::TrainResult r = nb::train(c, false);
  ASSERT_EQ(r.steps, 40);
  ASSERT_EQ(r.losses.size(), 4u);
  std::cerr << "distillation loss per 10 steps:";
  for (double l : r.losses) std::cerr << ' ' << l;
  std::cerr << "\n";
  EXPECT_GT(r.losses.front(), 0.0);
  EXPECT_LT(r.losses.back(), 0.5 * r.losses.front());
  nb::DepthNet depth1(c.depth);
  nb::PoseNet pose1(c.pose);
  nb::load_checkpoint_nets(c.out_dir, depth1, pose1);
  const auto before = depth0->named_parameters();
  for (const auto& p : depth1->named_parameters()) EXPECT_TRUE(torch::equal(p.value(), before[p.key()])) << p.key();
}

TEST(TrainConfig, DistillationNeedsTheRefinementsLevels) {
  nb::TrainConfig c = nb::test::tiny_train_config(nb::test::temp_dir("torch_distill_config"));
  YAML::Node root = nb::train_config_to_yaml(c);
  nb::apply_yaml_override(root, "loss.distill=1");
  nb::apply_yaml_override(root, "refine.levels=[]");
  try {
    nb::read_train_config(root, "t.yaml");
    ADD_FAILURE() << "accepted loss.distill without refine.levels";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'loss.distill'"), std::string::npos) << e.what();
  }
  nb::apply_yaml_override(root, "refine.levels=[1, 0]");
  EXPECT_DOUBLE_EQ(nb::read_train_config(root, "t.yaml").distill, 1.0);
}

// One run per out_dir: a second run on a folder whose lock is held is refused naming the holder, before it
// writes there.
TEST(Training, ASecondRunOnAHeldOutDirIsRefused) {
  nb::TrainConfig c = nb::test::tiny_train_config(nb::test::temp_dir("torch_run_lock"));
  c.val_sequences.clear();
  c.max_steps = 1;
  std::filesystem::create_directories(c.out_dir);
  const nb::RunLock first(c.out_dir);
  try {
    nb::train(c, false);
    ADD_FAILURE() << "a second run on a held out_dir was accepted";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another run (pid "), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(c.out_dir + "/log.jsonl"));
  EXPECT_FALSE(std::filesystem::exists(c.out_dir + "/checkpoint.pt"));
}
