// Losses: closed-form SSIM / cycle cases, and the cross-check of SSIM, photometric error, Euler angles,
// view synthesis, cycle, smoothness and the whole window objective against an independent PyTorch
// Python implementation (tests/torch/cross_check.py run by Debian's /usr/bin/python3).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "nb/base/error.h"
#include "nb/geometry/window_edges.h"
#include "nb/losses/cycle_consistency.h"
#include "nb/losses/photometric.h"
#include "nb/losses/pose_distillation.h"
#include "nb/losses/smoothness.h"
#include "nb/losses/ssim.h"
#include "nb/losses/window_loss.h"
#include "nb/models/pose_net.h"
#include "nb/torch/geometry.h"
#include "support/test_data.h"

namespace {
const auto kF64 = torch::TensorOptions().dtype(torch::kFloat64);

TEST(Ssim, ConstantImagesMatchClosedForm) {
  // Constant images: all variances vanish, SSIM = (2 a b + C1) / (a^2 + b^2 + C1).
  const double a = 0.3, b = 0.7, C1 = 1e-4;
  const auto s = nb::ssim(torch::full({1, 3, 5, 6}, a, kF64), torch::full({1, 3, 5, 6}, b, kF64));
  EXPECT_NEAR(s.min().item<double>(), (2 * a * b + C1) / (a * a + b * b + C1), 1e-12);
  EXPECT_NEAR(s.max().item<double>(), (2 * a * b + C1) / (a * a + b * b + C1), 1e-12);
  const auto x = torch::rand({2, 3, 8, 9}, kF64);
  EXPECT_NEAR(nb::ssim(x, x).min().item<double>(), 1.0, 1e-12);
  EXPECT_LT(nb::ssim(x, torch::rand({2, 3, 8, 9}, kF64)).mean().item<double>(), 0.5);
}

TEST(Ssim, MatchesTheAvgPoolFormulationWithGradientsAtEverySize) {
  // The textbook formulation: 3x3 means by avg_pool2d over a reflection-padded image; values and the
  // gradient of both inputs, down to 2 pixels in either dimension (the smallest reflection allows).
  namespace F = torch::nn::functional;
  const auto pool = [](const torch::Tensor& t) {
    return F::avg_pool2d(F::pad(t, F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReflect)),
                         F::AvgPool2dFuncOptions(3).stride(1));
  };
  const auto reference = [&](const torch::Tensor& x, const torch::Tensor& y) {
    const double C1 = 1e-4, C2 = 9e-4;
    const auto mx = pool(x), my = pool(y);
    const auto sx = pool(x * x) - mx * mx, sy = pool(y * y) - my * my, sxy = pool(x * y) - mx * my;
    return (2 * mx * my + C1) * (2 * sxy + C2) / ((mx * mx + my * my + C1) * (sx + sy + C2));
  };
  torch::manual_seed(3);
  for (const auto& [h, w] : std::vector<std::pair<int64_t, int64_t>>{{2, 2}, {2, 7}, {5, 3}, {16, 21}}) {
    const auto x = torch::rand({2, 3, h, w}, kF64).requires_grad_(),
               y = torch::rand({2, 3, h, w}, kF64).requires_grad_();
    const auto weights = torch::rand({2, 3, h, w}, kF64);
    const auto got = nb::ssim(x, y), want = reference(x, y);
    EXPECT_LT((got - want).abs().max().item<double>(), 1e-12) << h << "x" << w;
    const auto g = torch::autograd::grad({(got * weights).sum()}, {x, y});
    const auto r = torch::autograd::grad({(want * weights).sum()}, {x, y});
    EXPECT_LT((g[0] - r[0]).abs().max().item<double>(), 1e-9) << h << "x" << w;
    EXPECT_LT((g[1] - r[1]).abs().max().item<double>(), 1e-9) << h << "x" << w;
  }
}

TEST(Photometric, PureL1WhenSsimWeightIsZero) {
  const auto x = torch::rand({1, 3, 4, 4}, kF64), y = torch::rand({1, 3, 4, 4}, kF64);
  EXPECT_TRUE(torch::allclose(nb::photometric_error(x, y, 0.0), (x - y).abs().mean(1, true)));
  const auto mask = torch::zeros({1, 1, 4, 4}, kF64);
  EXPECT_EQ(nb::masked_mean(nb::photometric_error(x, y, 0.25), mask).item<double>(), 0.0);
}

TEST(Cycle, ZeroForAConsistentGraphAndClosedFormOtherwise) {
  // Poses of 3 views in a world frame; T_ij = T_j_w T_world_i maps points of view i into view j.
  const int n = 3;
  const auto world_from = nb::torch_geo::pose_vec_to_matrix(torch::randn({n, 6}, kF64) * 0.3);
  std::vector<torch::Tensor> edges;
  for (const auto& [i, j] : nb::pose_edges(n))
    edges.push_back(torch::mm(nb::torch_geo::inverse_rigid(world_from[j].unsqueeze(0))[0], world_from[i]));
  const auto T = torch::stack(edges).unsqueeze(0);
  EXPECT_LT(nb::cycle_consistency_loss(T, n).item<double>(), 1e-12);
  // Two views, T_01 = translation a, T_10 = identity: T_10 T_01 - I has only the column a.
  auto T2 = torch::eye(4, kF64).repeat({1, 2, 1, 1});
  T2[0][0][0][3] = 0.3;
  T2[0][0][1][3] = -0.6;
  EXPECT_NEAR(nb::cycle_consistency_loss(T2, 2).item<double>(), 0.9 / 12, 1e-12);
}

// A consistent forward graph of n views, 0.8 m a frame with some yaw, each edge perturbed as a net's
// prediction is (noise 0: consistent).
torch::Tensor forward_window_edges(int n, int trial, double noise) {
  auto world_from = torch::zeros({n, 6}, kF64);
  for (int v = 0; v < n; ++v) {
    world_from[v][2] = 0.8 * v;                 // forward (z)
    world_from[v][4] = 0.05 * v * (trial - 2);  // some yaw
  }
  const auto poses = nb::torch_geo::pose_vec_to_matrix(world_from);
  std::vector<torch::Tensor> edges;
  for (const auto& [i, j] : nb::pose_edges(n)) {
    const auto T = torch::mm(nb::torch_geo::inverse_rigid(poses[j].unsqueeze(0))[0], poses[i]);
    edges.push_back(torch::mm(nb::torch_geo::pose_vec_to_matrix(torch::randn({1, 6}, kF64) * noise)[0], T));
  }
  return torch::stack(edges).unsqueeze(0);
}

// The cycle term of these edges with every translation scaled by s.
double cycle_at_scale(const torch::Tensor& T, int n, double s, nb::CycleForm form) {
  auto Ts = T.clone();
  Ts.select(3, 3).slice(2, 0, 3).mul_(s);  // the translation column
  return nb::cycle_consistency_loss(Ts, n, form).item<double>();
}

// Its derivative in s, by central differences.
double cycle_scale_slope(const torch::Tensor& T, int n, double s, nb::CycleForm form) {
  const double h = 1e-4;
  return (cycle_at_scale(T, n, s + h, form) - cycle_at_scale(T, n, s - h, form)) / (2 * h);
}

// The paper's cycle term of inconsistent edges is A + s B when every translation is scaled by s: the rotation
// entries A do not depend on it, the translation column is linear in it. So its derivative in s is its
// translation share B > 0 at every scale: the term always pulls the window's motions shorter, more on faster
// windows.
TEST(Cycle, PullsMotionsShorterByItsTranslationShare) {
  torch::manual_seed(3);
  const int n = 3;
  for (int trial = 0; trial < 5; ++trial) {
    const auto T = forward_window_edges(n, trial, 0.02);
    const auto scaled = [&](double s) { return cycle_at_scale(T, n, s, nb::CycleForm::paper); };
    const double rotation_share = scaled(0.0), translation_share = scaled(1.0) - rotation_share;
    EXPECT_GT(translation_share, 0.1 * scaled(1.0)) << trial;
    for (double s : {0.5, 1.0, 1.5}) {
      EXPECT_NEAR(cycle_scale_slope(T, n, s, nb::CycleForm::paper), translation_share, 1e-9)
          << "trial " << trial << " scale " << s;
      EXPECT_NEAR(scaled(s), rotation_share + s * translation_share, 1e-12) << "trial " << trial << " scale " << s;
    }
  }
}

// The scale-free form on the same edges: the same value at every uniform translation scale (up to its 1 mm
// floor on the lengths), so no pull on the speed, zero on a consistent graph, and the closed form of a
// two-view cycle.
TEST(Cycle, ScaleFreeFormIsNeutralToAUniformScaleAndZeroWhenConsistent) {
  torch::manual_seed(3);
  const int n = 3;
  for (int trial = 0; trial < 5; ++trial) {
    const auto T = forward_window_edges(n, trial, 0.02);
    const auto scaled = [&](double s) { return cycle_at_scale(T, n, s, nb::CycleForm::scale_free); };
    EXPECT_GT(scaled(1.0), 1e-3) << trial;
    for (double s : {0.5, 1.5, 3.0}) {
      EXPECT_NEAR(scaled(s), scaled(1.0), 1e-5 * scaled(1.0)) << "trial " << trial << " scale " << s;
      EXPECT_LT(std::abs(cycle_scale_slope(T, n, s, nb::CycleForm::scale_free)), 1e-5 * scaled(1.0))
          << "trial " << trial << " scale " << s;
    }
    EXPECT_LT(
        nb::cycle_consistency_loss(forward_window_edges(n, trial, 0.0), n, nb::CycleForm::scale_free).item<double>(),
        1e-12);
  }
  // Two views, T_01 = translation a, T_10 = identity: the cycle's column is a, the mean length (|a| + 0) / 2.
  auto T2 = torch::eye(4, kF64).repeat({1, 2, 1, 1});
  T2[0][0][0][3] = 0.3;
  T2[0][0][1][3] = -0.6;
  const double mean_length = (std::sqrt(0.45 + 1e-6) + std::sqrt(1e-6)) / 2;
  EXPECT_NEAR(nb::cycle_consistency_loss(T2, 2, nb::CycleForm::scale_free).item<double>(), 0.9 / mean_length / 12,
              1e-12);
}

// The mean over edges of the summed |pose - target| entries; the targets get no gradient.
TEST(Distillation, MeanL1OverEdgesAndNoGradientToTheTargets) {
  const auto poses = torch::tensor({0.1, 0.2, 0.9, 0.01, 0.0, -0.02, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0}, torch::kFloat64)
                         .view({1, 2, 6})
                         .requires_grad_(true);
  const auto targets = torch::zeros({1, 2, 6}, torch::kFloat64).requires_grad_(true);
  const auto loss = nb::pose_distillation_loss(poses, targets);
  EXPECT_NEAR(loss.item<double>(), ((0.1 + 0.2 + 0.9 + 0.01 + 0.02) + 1.0) / 2, 1e-12);
  loss.backward();
  EXPECT_NEAR(poses.grad()[0][0][2].item<double>(), 0.5, 1e-12);  // sign(0.9) / 2 edges
  EXPECT_FALSE(targets.grad().defined());
  EXPECT_THROW(nb::pose_distillation_loss(poses, torch::zeros({1, 3, 6})), nb::Error);
}

TEST(Smoothness, ZeroForConstantDisparityAndScaleInvariant) {
  const auto img = torch::rand({2, 3, 6, 7}, kF64);
  EXPECT_LT(nb::edge_aware_smoothness(torch::full({2, 1, 6, 7}, 0.4, kF64), img).item<double>(), 1e-12);
  const auto d = torch::rand({2, 1, 6, 7}, kF64) + 0.1;
  EXPECT_NEAR(nb::edge_aware_smoothness(d, img).item<double>(), nb::edge_aware_smoothness(3 * d, img).item<double>(),
              1e-6);
}

// Raw float64 tensors + manifest for the Python side.
class Dump {
 public:
  explicit Dump(std::string dir) : dir_(std::move(dir)), manifest_(dir_ + "/manifest.txt") {}
  void add(const std::string& name, const torch::Tensor& t) {
    const auto c = t.detach().to(torch::kFloat64).contiguous();
    std::ofstream(dir_ + "/" + name + ".bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(c.data_ptr<double>()), static_cast<std::streamsize>(c.numel() * 8));
    manifest_ << name;
    for (auto s : c.sizes()) manifest_ << ' ' << s;
    manifest_ << '\n';
  }
  void close() { manifest_.close(); }

 private:
  std::string dir_;
  std::ofstream manifest_;
};

// loss.full_resolution false (SfMLearner's pyramid): a disparity smaller than the input is scored on the batch
// box-filtered to its size, intrinsics scaled; at the input size nothing changes. So the two-scale objective
// is the mean of the full-size scale alone and the half-size scale on downsampled_batch(batch, 2).
TEST(WindowLoss, PyramidScoresEachScaleOnTheBatchAtItsSize) {
  const int64_t B = 1, N = 3, H = 16, W = 24;
  torch::manual_seed(7);
  nb::WindowBatch batch;
  batch.frames = torch::rand({B, N, 3, H, W}, kF64);
  batch.right = torch::rand({B, 3, H, W}, kF64);
  batch.K = torch::tensor({20.0, 0.0, 11.5, 0.0, 20.0, 7.5, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3});
  batch.K_inv = torch::linalg_inv(batch.K);
  batch.T_right_left = torch::eye(4, kF64).repeat({B, 1, 1});
  batch.T_right_left.select(1, 0).select(1, 3).fill_(-0.5);
  const auto full = torch::rand({B * N, 1, H, W}, kF64), half = torch::rand({B * N, 1, H / 2, W / 2}, kF64);
  const auto poses = torch::randn({B, N * (N - 1), 6}, kF64) * 0.05;
  nb::WindowLossOptions o;
  o.cycle = o.smoothness = 0;
  o.full_resolution = false;
  const auto both = nb::window_loss(batch, {full, half}, poses, o).terms;
  const auto first = nb::window_loss(batch, {full}, poses, o).terms;
  const auto second = nb::window_loss(nb::downsampled_batch(batch, 2), {half}, poses, o).terms;
  for (const char* term : {"temporal", "stereo"}) {
    EXPECT_NEAR(both.at(term), (first.at(term) + second.at(term)) / 2, 1e-12) << term;
    EXPECT_GT(std::abs(first.at(term) - second.at(term)), 1e-6) << term;  // the two scales differ
  }
  // Full resolution upsamples the half-size disparity instead: another value.
  o.full_resolution = true;
  EXPECT_GT(std::abs(nb::window_loss(batch, {full, half}, poses, o).terms.at("temporal") - both.at("temporal")), 1e-6);
}

TEST(CrossCheck, MatchesIndependentPythonImplementation) {
  const char* python = "/usr/bin/python3";
  if (!std::filesystem::exists(python)) GTEST_SKIP() << "Debian's /usr/bin/python3 not found";
  if (std::system("/usr/bin/python3 -c 'import torch, numpy' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no torch";
  torch::manual_seed(7);
  const std::string dir = nb::test::temp_dir("torch_cross_check");
  Dump dump(dir);
  const int64_t B = 2, N = 3, H = 16, W = 24;
  const auto img_a = torch::rand({B, 3, H, W}, kF64), img_b = torch::rand({B, 3, H, W}, kF64);
  const auto depth = 2.0 + 8.0 * torch::rand({B, 1, H, W}, kF64);
  const auto pose_vec =
      torch::tensor({0.1, -0.05, 0.3, 0.02, -0.04, 0.03, -0.2, 0.1, 0.5, -0.03, 0.05, 0.01}, kF64).view({B, 6});
  auto K = torch::tensor({20.0, 0.0, 11.5, 0.0, 18.0, 7.5, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3}).repeat({B, 1, 1});
  const auto euler = torch::randn({5, 3}, kF64);
  const double a = 0.25;
  dump.add("img_a", img_a);
  dump.add("img_b", img_b);
  dump.add("depth", depth);
  dump.add("pose_vec", pose_vec);
  dump.add("K", K);
  dump.add("euler", euler);
  dump.add("out_ssim", nb::ssim(img_a, img_b));
  dump.add("out_photometric", nb::photometric_error(img_a, img_b, a));
  dump.add("out_rotation", nb::torch_geo::euler_to_rotation(euler));
  const auto syn = nb::torch_geo::synthesise_view(img_b, depth, nb::torch_geo::pose_vec_to_matrix(pose_vec), K,
                                                  torch::linalg_inv(K));
  dump.add("out_synth_image", syn.image);
  dump.add("out_synth_valid", syn.valid);
  EXPECT_GT(syn.valid.mean().item<double>(), 0.3);  // the check covers valid and invalid pixels
  EXPECT_LT(syn.valid.mean().item<double>(), 1.0);

  // The window objective on a random window: 2 disparity scales, small motions.
  nb::WindowBatch batch;
  batch.frames = torch::rand({B, N, 3, H * 2, W * 2}, kF64);
  batch.right = torch::rand({B, 3, H * 2, W * 2}, kF64);
  batch.K = K * torch::tensor({2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0}, kF64).view({1, 3, 3});
  batch.K_inv = torch::linalg_inv(batch.K);
  batch.T_right_left = torch::eye(4, kF64).repeat({B, 1, 1});
  batch.T_right_left.select(1, 0).select(1, 3).fill_(-0.5);
  const std::vector<torch::Tensor> disps = {torch::rand({B * N, 1, H * 2, W * 2}, kF64),
                                            torch::rand({B * N, 1, H, W}, kF64)};
  const auto poses = torch::randn({B, N * (N - 1), 6}, kF64) * 0.05;
  nb::WindowLossOptions o;
  o.ssim_weight = a;
  o.cycle = 0.5;
  o.smoothness = 0.01;
  o.min_depth = 0.5;
  o.max_depth = 50;
  const auto loss = nb::window_loss(batch, disps, poses, o);
  dump.add("frames", batch.frames);
  dump.add("right", batch.right);
  dump.add("K_window", batch.K);
  dump.add("T_right_left", batch.T_right_left);
  dump.add("disp0", disps[0]);
  dump.add("disp1", disps[1]);
  dump.add("poses", poses);
  dump.add("params", torch::tensor({a, o.temporal, o.stereo, o.cycle, o.smoothness, o.min_depth, o.max_depth}, kF64));
  const auto T = nb::torch_geo::pose_vec_to_matrix(poses.reshape({-1, 6})).view({B, N * (N - 1), 4, 4});
  dump.add("out_cycle", nb::cycle_consistency_loss(T, N));
  dump.add("out_cycle_scale_free", nb::cycle_consistency_loss(T, N, nb::CycleForm::scale_free));
  dump.add("out_smoothness", nb::edge_aware_smoothness(disps[0], batch.frames.view({B * N, 3, H * 2, W * 2})));
  dump.add("out_window_loss", loss.total);
  o.temporal_level = 1;  // the coarse-to-fine path (synth.yaml): the temporal term at half the size
  dump.add("out_window_loss_coarse", nb::window_loss(batch, disps, poses, o).total);
  o.temporal_level = 0;
  o.automask = true;
  dump.add("out_window_loss_automask", nb::window_loss(batch, disps, poses, o).total);
  o.min_reprojection = true;
  dump.add("out_window_loss_both", nb::window_loss(batch, disps, poses, o).total);
  o.automask = false;
  dump.add("out_window_loss_min_reprojection", nb::window_loss(batch, disps, poses, o).total);
  {
    // Auto-masking's per-pixel minimum with the unwarped error, under minimum reprojection: finite gradients
    // that still reach the poses and the depth.
    o.automask = true;
    auto p = poses.clone().requires_grad_(true);
    auto d = disps[0].clone().requires_grad_(true);
    nb::window_loss(batch, {d, disps[1]}, p, o).total.backward();
    EXPECT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
    EXPECT_TRUE(torch::isfinite(d.grad()).all().item<bool>());
    EXPECT_GT(p.grad().abs().sum().item<double>(), 0);
  }
  dump.close();
  const auto script = std::filesystem::path(__FILE__).parent_path() / "cross_check.py";
  const std::string cmd = std::string(python) + " " + script.string() + " " + dir + " > " + dir + "/result.txt 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream result(dir + "/result.txt");
  const std::string text((std::istreambuf_iterator<char>(result)), std::istreambuf_iterator<char>());
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("OK"), std::string::npos) << text;
}

}  // namespace
