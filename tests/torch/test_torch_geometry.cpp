// Torch camera geometry: Euler angles against the Eigen version, autograd against central differences,
// closed-form view synthesis (identity and a known stereo shift), a rendered synthetic turn whose true
// motion is the photometric minimum (and its mirror image that of the mirrored window), why the temporal
// term starts at a coarse image level, the dataset's rescaled intrinsics on real KITTI frames, and its
// strided and reversed windows.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <set>

#include "nb/base/error.h"
#include "nb/geometry/euler.h"
#include "nb/losses/photometric.h"
#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/synth/synth_scene.h"
#include "nb/synth/synth_writer.h"
#include "nb/torch/geometry.h"
#include "nb/torch/runtime.h"
#include "nb/torch/window_dataset.h"
#include "support/test_data.h"

namespace {
namespace tg = nb::torch_geo;
const auto kF64 = torch::TensorOptions().dtype(torch::kFloat64);

TEST(TorchGeometry, EulerMatchesEigenConvention) {
  const auto e = torch::randn({20, 3}, kF64) * 1.2;
  const auto R = tg::euler_to_rotation(e);
  for (int64_t b = 0; b < e.size(0); ++b) {
    const Eigen::Vector3d v(e[b][0].item<double>(), e[b][1].item<double>(), e[b][2].item<double>());
    const Eigen::Matrix3d ref = nb::euler_to_rotation(v);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(R[b][r][c].item<double>(), ref(r, c), 1e-12);
  }
}

TEST(TorchGeometry, PoseMatrixInverse) {
  const auto T = tg::pose_vec_to_matrix(torch::randn({4, 6}, kF64));
  EXPECT_TRUE(
      torch::allclose(torch::bmm(T, tg::inverse_rigid(T)), torch::eye(4, kF64).expand({4, 4, 4}), 1e-12, 1e-12));
}

// Central-difference gradient of scalar f at x, compared with autograd.
void expect_gradient_matches(const std::function<torch::Tensor(const torch::Tensor&)>& f, torch::Tensor x, double tol) {
  x = x.detach().clone().set_requires_grad(true);
  f(x).backward();
  const auto analytic = x.grad().clone();
  auto flat = x.detach().clone().view(-1);
  const double h = 1e-6;
  for (int64_t k = 0; k < flat.numel(); ++k) {
    auto xp = flat.clone(), xm = flat.clone();
    xp[k] += h;
    xm[k] -= h;
    const double num = (f(xp.view(x.sizes())).item<double>() - f(xm.view(x.sizes())).item<double>()) / (2 * h);
    EXPECT_NEAR(analytic.view(-1)[k].item<double>(), num, tol) << "component " << k;
  }
}

TEST(TorchGeometry, EulerGradientMatchesNumerical) {
  const auto w = torch::randn({2, 3, 3}, kF64);
  expect_gradient_matches([&](const torch::Tensor& e) { return (tg::euler_to_rotation(e) * w).sum(); },
                          torch::randn({2, 3}, kF64), 1e-7);
}

TEST(TorchGeometry, ViewSynthesisGradientMatchesNumerical) {
  // Smooth image so bilinear sampling is differentiable almost everywhere at the sampled points.
  const int64_t H = 12, W = 16;
  const auto ys = torch::arange(H, kF64).view({1, 1, H, 1}), xs = torch::arange(W, kF64).view({1, 1, 1, W});
  const auto img = (0.5 + 0.3 * torch::sin(xs * 0.4 + ys * 0.2)).expand({1, 3, H, W}).contiguous();
  const auto depth = torch::full({1, 1, H, W}, 5.0, kF64);
  const auto K = torch::tensor({14.0, 0.0, 7.5, 0.0, 12.0, 5.5, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3});
  const auto f = [&](const torch::Tensor& v) {
    const auto s = tg::synthesise_view(img, depth, tg::pose_vec_to_matrix(v), K, torch::linalg_inv(K));
    return (s.image * s.valid).sum();
  };
  expect_gradient_matches(f, torch::tensor({0.013, -0.021, 0.052, 0.011, 0.017, -0.009}, kF64).view({1, 6}), 1e-4);
}

TEST(TorchGeometry, IdentityPoseReproducesTheImage) {
  const int64_t H = 20, W = 30;
  const auto img = torch::rand({2, 3, H, W}, kF64);
  const auto depth = 1.0 + 10 * torch::rand({2, 1, H, W}, kF64);
  const auto K =
      torch::tensor({25.0, 0.0, 14.5, 0.0, 22.0, 9.5, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3}).repeat({2, 1, 1});
  const auto s = tg::synthesise_view(img, depth, torch::eye(4, kF64).repeat({2, 1, 1}), K, torch::linalg_inv(K));
  EXPECT_LT((s.image - img).abs().max().item<double>(), 1e-9);
  EXPECT_EQ(s.valid.min().item<double>(), 1.0);
}

TEST(TorchGeometry, StereoShiftIsFxBaselineOverDepth) {
  // Target = left view at constant depth d; the right camera sees a point at u - fx b / d. Rebuilding the
  // left view from a right image that is the left one shifted by s = fx b / d pixels gives the left image
  // back, and marks the s columns whose source falls off the image as invalid.
  const int64_t H = 10, W = 40, shift = 4;
  const double fx = 20, d = 5, baseline = shift * d / fx;
  const auto left = torch::rand({1, 3, H, W}, kF64);
  auto right = torch::zeros_like(left);
  right.narrow(3, 0, W - shift).copy_(left.narrow(3, shift, W - shift));
  auto T_right_left = torch::eye(4, kF64).unsqueeze(0);
  T_right_left[0][0][3] = -baseline;
  const auto K = torch::tensor({fx, 0.0, 19.5, 0.0, fx, 4.5, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3});
  const auto s = tg::synthesise_view(right, torch::full({1, 1, H, W}, d, kF64), T_right_left, K, torch::linalg_inv(K));
  EXPECT_LT((s.image - left).narrow(3, shift, W - shift).abs().max().item<double>(), 1e-9);
  EXPECT_EQ(s.valid.narrow(3, 0, shift).max().item<double>(), 0.0);
  EXPECT_EQ(s.valid.narrow(3, shift, W - shift).min().item<double>(), 1.0);
}

// The synthetic town of the rendered-turn tests: seed 1 at 256x64 (synth.yaml's size), `frames` long.
nb::synth::SynthOptions street_options(int frames) {
  nb::synth::SynthOptions o;
  o.width = 256;
  o.height = 64;
  o.frames = frames;
  o.seed = 1;
  return o;
}

// Two rendered frames at a street corner (4.3 deg of yaw, 0.45 m forward) with the renderer's depth: the
// true motion must be the photometric minimum along the yaw direction (a sign or Euler-order error in the
// rotation path moves it), and descent from a quarter off must return to it.
TEST(TorchGeometry, RenderedTurnIsThePhotometricMinimum) {
  const nb::synth::SynthOptions o = street_options(120);
  const nb::synth::SynthScene scene(o);
  const auto& T_map_cam = scene.T_map_left();
  size_t i = 0;
  Eigen::Vector3d e;
  for (; i + 1 < T_map_cam.size(); ++i) {
    e = nb::rotation_to_euler((T_map_cam[i + 1].inverse() * T_map_cam[i]).linear());  // T_{i+1, i}
    if (std::abs(e.y()) > 0.06) break;
  }
  ASSERT_LT(i + 1, T_map_cam.size()) << "no turn in the first " << o.frames << " frames";
  const Eigen::Vector3d t = (T_map_cam[i + 1].inverse() * T_map_cam[i]).translation();
  cv::Mat bgr_i, bgr_j, depth_i;
  scene.render(i, 2, bgr_i, &depth_i, 2);
  scene.render(i + 1, 2, bgr_j, nullptr, 2);
  const auto target = nb::image_to_tensor(bgr_i).unsqueeze(0), source = nb::image_to_tensor(bgr_j).unsqueeze(0);
  const auto depth = torch::from_blob(depth_i.data, {1, 1, o.height, o.width}, torch::kFloat32).clamp(0.5, 80).clone();
  const auto K = nb::intrinsics_tensor(scene.rig().camera.K()).unsqueeze(0);
  const auto K_inv = torch::linalg_inv(K);
  const auto loss = [&](const torch::Tensor& v) {
    const auto s = tg::synthesise_view(source, depth, tg::pose_vec_to_matrix(v), K, K_inv);
    return nb::masked_mean(nb::photometric_error(s.image, target, 0.25), s.valid);
  };
  const auto with_yaw = [&](double yaw) {
    return torch::tensor({t.x(), t.y(), t.z(), e.x(), yaw, e.z()}, torch::kFloat32).view({1, 6});
  };
  double best_f = 0, best = 1e9;
  for (double f = -1.0; f <= 1.51; f += 0.25) {
    const double l = loss(with_yaw(f * e.y())).item<double>();
    if (l < best) best = l, best_f = f;
  }
  EXPECT_EQ(best_f, 1.0);
  EXPECT_LT(best, 0.3 * loss(torch::zeros({1, 6})).item<double>());

  auto v = with_yaw(0.75 * e.y()).requires_grad_(true);
  torch::optim::Adam adam({v}, torch::optim::AdamOptions(1e-3));
  for (int it = 0; it < 100; ++it) {
    adam.zero_grad();
    loss(v).backward();
    adam.step();
  }
  EXPECT_NEAR(v[0][4].item<double>(), e.y(), 0.05 * std::abs(e.y()));

  // The mirrored window (flip augmentation) is a turn the other way: (tx, ry, rz) change sign.
  nb::WindowSample pair;
  pair.frames = torch::stack({target[0], source[0]});
  cv::Mat bgr_right;
  scene.render(i, 3, bgr_right, nullptr, 2);
  pair.right = nb::image_to_tensor(bgr_right);
  pair.K = K[0];
  pair.T_right_left = torch::eye(4);
  pair.T_right_left[0][3] = -scene.rig().baseline;  // the right camera sits at +baseline along x
  const nb::WindowSample m = nb::mirrored(pair);
  const auto K_m = m.K.unsqueeze(0), depth_m = depth.flip({-1});
  const auto loss_m = [&](const torch::Tensor& v) {
    const auto s =
        tg::synthesise_view(m.frames[1].unsqueeze(0), depth_m, tg::pose_vec_to_matrix(v), K_m, torch::linalg_inv(K_m));
    return nb::masked_mean(nb::photometric_error(s.image, m.frames[0].unsqueeze(0), 0.25), s.valid).item<double>();
  };
  const auto mirrored_motion =
      torch::tensor({-t.x(), t.y(), t.z(), e.x(), -e.y(), -e.z()}, torch::kFloat32).view({1, 6});
  EXPECT_NEAR(loss_m(mirrored_motion), best, 0.2 * best);
  EXPECT_LT(loss_m(mirrored_motion), 0.3 * loss_m(with_yaw(e.y())));
  const auto stereo_error = [&](const nb::WindowSample& w, const torch::Tensor& d, const torch::Tensor& T_right_left) {
    const auto Kw = w.K.unsqueeze(0);
    const auto s = tg::synthesise_view(w.right.unsqueeze(0), d, T_right_left.unsqueeze(0), Kw, torch::linalg_inv(Kw));
    return nb::masked_mean(nb::photometric_error(s.image, w.frames[0].unsqueeze(0), 0.25), s.valid).item<double>();
  };
  const double stereo = stereo_error(pair, depth, pair.T_right_left);
  EXPECT_NEAR(stereo_error(m, depth_m, m.T_right_left), stereo, 0.2 * stereo);
  EXPECT_LT(stereo_error(m, depth_m, m.T_right_left), 0.5 * stereo_error(m, depth_m, pair.T_right_left));
}

// Why the temporal term starts coarse (WindowLossOptions::temporal_level), on rendered pairs with the
// renderer's depth (sky far): with zero predicted yaw at a turn of ~4 deg, the window objective pulls toward
// the turn less than it pulls a straight back from 0.57 deg of false yaw at the input size (so a pose net
// learns never to turn), and more at 1/8 of it (the measured ratios per level are in the README).
TEST(TorchGeometry, CoarseLevelLetsTurnsOutweighStraights) {
  const nb::synth::SynthOptions o = street_options(200);
  const nb::synth::SynthScene scene(o);
  const auto& T_map_cam = scene.T_map_left();
  const auto K = nb::intrinsics_tensor(scene.rig().camera.K()).unsqueeze(0);
  // The objective of the pair (i, i + 1) with edge 01's yaw replaced by `yaw` (edge 10 and the rest true).
  const auto objective = [&](size_t i, int level) {
    nb::WindowBatch b;
    std::vector<torch::Tensor> images, disps;
    for (size_t f = i; f <= i + 1; ++f) {
      cv::Mat bgr, depth;
      scene.render(f, 2, bgr, &depth, 2);
      images.push_back(nb::image_to_tensor(bgr));
      const auto d = torch::from_blob(depth.data, {1, o.height, o.width}, torch::kFloat32).clone();
      disps.push_back(nb::depth_to_disp(d.masked_fill(d <= 0, 80.0), 0.5, 80.0));
    }
    b.frames = torch::stack(images).unsqueeze(0);
    b.right = b.frames.select(1, 0);
    b.K = K;
    b.K_inv = torch::linalg_inv(K);
    b.T_right_left = torch::eye(4).unsqueeze(0);
    const auto vec = [](const nb::Pose& T) {
      const Eigen::Vector3d t = T.translation(), e = nb::rotation_to_euler(T.linear());
      return std::vector<float>{float(t.x()), float(t.y()), float(t.z()), float(e.x()), float(e.y()), float(e.z())};
    };
    const nb::Pose T_1_0 = T_map_cam[i + 1].inverse() * T_map_cam[i];
    const auto v01 = vec(T_1_0), v10 = vec(T_1_0.inverse());
    nb::WindowLossOptions lo;
    lo.stereo = lo.cycle = lo.smoothness = 0;
    lo.min_depth = 0.5;
    lo.max_depth = 80;
    lo.temporal_level = level;
    const auto disp = torch::stack(disps);
    return [=](const torch::Tensor& yaw) {
      auto first = torch::tensor(v01).index_put_({4}, 0.0f);
      const auto poses =
          torch::stack({first + yaw * torch::tensor({0.f, 0.f, 0.f, 0.f, 1.f, 0.f}), torch::tensor(v10)}).unsqueeze(0);
      return nb::window_loss(b, {disp}, poses, lo).total;
    };
  };
  std::vector<size_t> turns, straights;
  std::vector<double> true_yaw;
  for (size_t i = 0; i + 1 < T_map_cam.size(); ++i) {
    const double yaw = nb::rotation_to_euler((T_map_cam[i + 1].inverse() * T_map_cam[i]).linear()).y();
    if (std::abs(yaw) > 0.05 && turns.size() < 3 && (turns.empty() || i > turns.back() + 3))
      turns.push_back(i), true_yaw.push_back(yaw);
    if (std::abs(yaw) < 0.002 && straights.size() < 3 && (straights.empty() || i > straights.back() + 20))
      straights.push_back(i);
  }
  ASSERT_EQ(turns.size(), 3u);
  ASSERT_EQ(straights.size(), 3u);
  double ratio[2];
  for (const int level : {0, 3}) {
    double toward_turn = 0, back_to_straight = 0;
    for (size_t k = 0; k < 3; ++k) {
      const auto turn = objective(turns[k], level);
      auto yaw = torch::zeros({}, torch::requires_grad());
      turn(yaw).backward();
      toward_turn += -yaw.grad().item<double>() * (true_yaw[k] > 0 ? 1 : -1) / 3;
      const auto straight = objective(straights[k], level);
      const double yaw_true =
          nb::rotation_to_euler((T_map_cam[straights[k] + 1].inverse() * T_map_cam[straights[k]]).linear()).y();
      back_to_straight +=
          (straight(torch::tensor(yaw_true + 0.01)).item<double>() - straight(torch::tensor(yaw_true)).item<double>()) /
          0.01 / 3;
    }
    EXPECT_GT(toward_turn, 0) << "level " << level;
    ratio[level ? 1 : 0] = toward_turn / back_to_straight;
  }
  EXPECT_LT(ratio[0], 0.5);
  EXPECT_GT(ratio[1], 1.0);
  EXPECT_GT(ratio[1], 4 * ratio[0]);
}

TEST(TorchGeometry, PointsBehindTheCameraAreInvalid) {
  const auto K = torch::tensor({10.0, 0.0, 4.5, 0.0, 10.0, 4.5, 0.0, 0.0, 1.0}, kF64).view({1, 3, 3});
  const auto pts = tg::backproject(torch::full({1, 1, 10, 10}, 2.0, kF64), torch::linalg_inv(K));
  auto T = torch::eye(4, kF64).unsqueeze(0);
  T[0][2][3] = -3.0;  // move the camera 3 m forward past the plane at 2 m
  EXPECT_EQ(tg::project(tg::transform_points(T, pts), K, 10, 10).valid.max().item<double>(), 0.0);
}

TEST(TorchRuntime, DeviceSelection) {
  EXPECT_TRUE(nb::select_device("cpu").is_cpu());
  EXPECT_THROW(nb::select_device("tpu", "run.device"), nb::Error);
  if (!torch::cuda::is_available()) {
    EXPECT_TRUE(nb::select_device("auto").is_cpu());
    EXPECT_THROW(nb::select_device("cuda"), nb::Error);
  }
}

// A convolution under the guard runs in bfloat16 (its result differs from float32's, within bfloat16's 8-bit
// mantissa) and the autocast state is as before once the guard ends; disabled, the guard changes nothing.
TEST(TorchRuntime, CpuBfloat16AutocastIsScopedAndClose) {
  torch::manual_seed(3);
  const auto x = torch::randn({2, 8, 16, 16}), w = torch::randn({8, 8, 3, 3});
  const auto exact = torch::conv2d(x, w);
  torch::Tensor cast, plain;
  {
    const nb::CpuBfloat16Autocast guard(true);
    cast = torch::conv2d(x, w);
  }
  {
    const nb::CpuBfloat16Autocast guard(false);
    plain = torch::conv2d(x, w);
  }
  EXPECT_EQ(cast.scalar_type(), torch::kBFloat16);
  const double rel = ((cast.to(torch::kFloat32) - exact).abs().mean() / exact.abs().mean()).item<double>();
  EXPECT_GT(rel, 1e-5);
  EXPECT_LT(rel, 2e-2);
  EXPECT_TRUE(torch::equal(plain, exact));
  EXPECT_EQ(torch::conv2d(x, w).scalar_type(), torch::kFloat32);  // the guard's scope ended
}

TEST(WindowDataset, RealKittiFramesWithRescaledIntrinsics) {
  NB_REQUIRE_SHARED_DATA();
  nb::WindowDatasetOptions o;
  o.root = nb::test::shared_data("kitti");
  o.sequences = {"00"};
  o.width = 416;
  o.height = 128;
  o.window = 2;  // only frames 0 and 1 are present in colour
  const nb::WindowDataset ds(o);
  ASSERT_EQ(ds.size(), 1u);
  const auto s = ds.get(0);
  EXPECT_EQ(s.frames.sizes(), (std::vector<int64_t>{2, 3, 128, 416}));
  EXPECT_EQ(s.right.sizes(), (std::vector<int64_t>{3, 128, 416}));
  EXPECT_GE(s.frames.min().item<float>(), 0.f);
  EXPECT_LE(s.frames.max().item<float>(), 1.f);
  EXPECT_GT(s.frames.std().item<float>(), 0.05f);
  // KITTI seq 00 calib (fx = 718.856, cx = 607.1928 at 1241x376) scaled to 416x128.
  EXPECT_NEAR(s.K[0][0].item<float>(), 718.856 * 416 / 1241, 1e-3);
  EXPECT_NEAR(s.K[1][2].item<float>(), 185.2157 * 128 / 376, 1e-3);
  // Right camera about 0.54 m to the right: points of the left frame move by -b in x.
  EXPECT_NEAR(s.T_right_left[0][3].item<float>(), -0.537, 0.01);
  // Consecutive frames differ, but less than unrelated noise would.
  const double diff = (s.frames[0] - s.frames[1]).abs().mean().item<double>();
  EXPECT_GT(diff, 0.005);
  EXPECT_LT(diff, 0.2);
}

TEST(WindowDataset, StridedAndReversedWindowsAreTheConsecutiveOnesFrames) {
  nb::synth::SynthOptions so;
  so.width = 64;
  so.height = 32;
  so.frames = 6;
  so.threads = 2;
  const std::string root = nb::test::temp_dir("window_strides");
  nb::synth::generate_sequence(so, root, "00");
  nb::WindowDatasetOptions o;
  o.root = root;
  o.sequences = {"00"};
  o.width = 64;
  o.height = 32;
  const nb::WindowDataset consecutive(o);  // window t = frames t, t+1, t+2
  ASSERT_EQ(consecutive.size(), 4u);
  o.strides = {1, 2};
  const nb::WindowDataset all(o);
  // 6 frames, N = 3: stride 1 starts at 0..3, stride 2 at 0..1.
  ASSERT_EQ(all.size(), 6u);
  std::set<std::vector<size_t>> listed;
  for (size_t i = 0; i < all.size(); ++i) listed.insert(all.frames_of(i));
  EXPECT_EQ(listed, (std::set<std::vector<size_t>>{{0, 1, 2}, {1, 2, 3}, {2, 3, 4}, {3, 4, 5}, {0, 2, 4}, {1, 3, 5}}));
  const nb::KittiSequence& seq = all.sequence_of(0);
  const auto image = [&](int camera, size_t f) { return nb::image_to_tensor(seq.image(camera, f, true, 64, 32)); };
  for (size_t i = 0; i < all.size(); ++i) {
    const auto frames = all.frames_of(i);
    EXPECT_EQ(all.first_frame(i), frames[0]);
    const nb::WindowSample s = all.get(i);
    for (size_t k = 0; k < 3; ++k)
      EXPECT_TRUE(torch::equal(s.frames[static_cast<int64_t>(k)], image(2, frames[k])))
          << "window " << i << " frame " << k;
    // The right image is the first frame's, so the stereo term stays on the frame the window starts with.
    EXPECT_TRUE(torch::equal(s.right, image(3, frames[0]))) << "window " << i;
    EXPECT_TRUE(torch::equal(s.K, consecutive.get(0).K));
  }
  // The consecutive windows are the ones listed before the options existed.
  for (size_t t = 0; t < consecutive.size(); ++t)
    EXPECT_EQ(consecutive.frames_of(t), (std::vector<size_t>{t, t + 1, t + 2}));
  o.strides = {3};  // a stride-3 window of 3 frames needs 7
  EXPECT_THROW(nb::WindowDataset{o}, nb::Error);
}

TEST(WindowDataset, ColourJitterKeepsRangeAndIsShared) {
  const auto frames = torch::rand({3, 3, 8, 8});
  const auto j = nb::colour_jitter(frames, nb::ColourJitter{}, 42);
  EXPECT_GE(j.min().item<float>(), 0.f);
  EXPECT_LE(j.max().item<float>(), 1.f);
  EXPECT_TRUE(torch::equal(j, nb::colour_jitter(frames, nb::ColourJitter{}, 42)));
  EXPECT_FALSE(torch::equal(j, nb::colour_jitter(frames, nb::ColourJitter{}, 43)));
  // The same change for every frame of a window: identical frames stay identical.
  const auto same = frames[0].unsqueeze(0).repeat({3, 1, 1, 1});
  const auto js = nb::colour_jitter(same, nb::ColourJitter{}, 5);
  EXPECT_TRUE(torch::allclose(js[0], js[2]));
  // Zero ranges: unchanged (up to the YIQ round trip).
  EXPECT_LT((nb::colour_jitter(frames, nb::ColourJitter{0, 0, 0, 0}, 1) - frames).abs().max().item<float>(), 2e-3f);
}

}  // namespace
