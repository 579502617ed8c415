// Test-time pose refinement (nb/refine/pose_refinement.h) against the renderer's truth: frames, depth and
// poses of the tiny synthetic world, the start perturbed as the pose net errs (motion too short, a yaw off).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "nb/base/error.h"
#include "nb/data/kitti_sequence.h"
#include "nb/geometry/euler.h"
#include "nb/geometry/window_edges.h"
#include "nb/refine/keyframe_tracking.h"
#include "nb/refine/pose_refinement.h"
#include "nb/torch/geometry.h"
#include "nb/torch/window_dataset.h"
#include "support/test_data.h"
#include "support/tiny_world.h"

namespace {

constexpr int kWidth = 128, kHeight = 64, kFirst = 10, kN = 3;

struct Window {
  torch::Tensor images;  // [1, 3N, H, W], the pose function's input
  torch::Tensor depth;   // [N, 1, H, W] the renderer's, metres (sky: far)
  torch::Tensor truth;   // [1, E, 6] T_j_i of every edge (i, j) as pose vectors
  torch::Tensor K;       // [3, 3] at (W, H)
  Eigen::Matrix3d K_matrix;
};

const Window& tiny_window() {
  static const Window w = [] {
    const std::string root = nb::test::temp_dir("pose_refinement_data");
    nb::test::write_tiny_sequence(root);
    const nb::KittiSequence seq(root, "00");
    const auto frames = nb::sequence_tensors(seq, 2, kFirst + kN, kWidth, kHeight);
    Window out;
    std::vector<torch::Tensor> views, depths, edges;
    for (int i = 0; i < kN; ++i) {
      views.push_back(frames[kFirst + i]);
      const cv::Mat d = seq.depth(2, kFirst + i, kWidth, kHeight);
      const auto t =
          torch::from_blob(const_cast<float*>(d.ptr<float>()), {1, 1, kHeight, kWidth}, torch::kFloat32).clone();
      depths.push_back(t.masked_fill(t <= 0, 80.0f));
    }
    for (const auto& [i, j] : nb::pose_edges(kN)) {
      const nb::Pose T_j_i = seq.poses()[kFirst + j].inverse() * seq.poses()[kFirst + i];
      const Eigen::Vector3d t = T_j_i.translation(), e = nb::rotation_to_euler(T_j_i.linear());
      edges.push_back(torch::tensor({t.x(), t.y(), t.z(), e.x(), e.y(), e.z()}, torch::kFloat32));
    }
    out.images = torch::cat(views, 0).unsqueeze(0);
    out.depth = torch::cat(depths, 0);
    out.truth = torch::stack(edges).unsqueeze(0);
    out.K_matrix = seq.camera(2, kWidth, kHeight).K();
    out.K = nb::intrinsics_tensor(out.K_matrix);
    return out;
  }();
  return w;
}

// The pose net's errors: every translation 0.7x the truth, every edge's yaw (ry) 0.01 rad off.
torch::Tensor perturbed(const torch::Tensor& truth) {
  auto p = truth.clone();
  p.narrow(2, 0, 3).mul_(0.7);
  p.narrow(2, 4, 1).add_(0.01);
  return p;
}

nb::PoseRefinementOptions preset_options(const std::string& method = "direct") {
  nb::PoseRefinementOptions o;
  o.method = method;
  o.levels = {2, 1, 0};
  o.iterations = 20;
  o.translation_step = 0.03;
  o.rotation_step = 1e-3;
  return o;
}

nb::PoseFunction constant(const torch::Tensor& poses) {
  return [poses](const torch::Tensor&) { return poses.clone(); };
}

nb::DepthFunction renderer_depth() {
  return [](const torch::Tensor& x) {
    EXPECT_EQ(x.size(0), kN);  // the window's frames, in order
    return tiny_window().depth.clone();
  };
}

// Per edge: |t - t_true| / |t_true| and the largest Euler angle error (rad).
std::pair<torch::Tensor, torch::Tensor> errors(const torch::Tensor& poses, const torch::Tensor& truth) {
  const auto t = poses.narrow(2, 0, 3), tt = truth.narrow(2, 0, 3);
  return {(t - tt).norm(2, 2) / tt.norm(2, 2),
          std::get<0>((poses.narrow(2, 3, 3) - truth.narrow(2, 3, 3)).abs().max(2))};
}

}  // namespace

class PoseRefinement : public ::testing::TestWithParam<std::string> {};

TEST_P(PoseRefinement, MovesAShortAndTurnedStartToTheRenderersMotion) {
  const Window& w = tiny_window();
  ASSERT_GT(w.truth.narrow(2, 0, 3).norm(2, 2).min().item<double>(), 0.3);  // the world moves: speeds to recover
  const auto start = perturbed(w.truth);
  nb::WindowLossOptions loss;
  const auto refine =
      nb::refined_pose_function(constant(start), renderer_depth(), w.K, loss, preset_options(GetParam()));
  const auto refined = refine(w.images);
  ASSERT_EQ(refined.sizes(), w.truth.sizes());
  const auto [t0, r0] = errors(start, w.truth);
  const auto [t1, r1] = errors(refined, w.truth);
  // Start: 30 % of every translation and 0.01 rad; refined: within 5 % and 2 mrad on every edge.
  EXPECT_NEAR(t0.min().item<double>(), 0.3, 0.02);
  EXPECT_LT(t1.max().item<double>(), 0.05) << "translation errors per edge " << t1;
  EXPECT_LT(r1.max().item<double>(), 2e-3) << "rotation errors per edge " << r1;
  EXPECT_FALSE(refined.requires_grad());
}

TEST_P(PoseRefinement, StaysAtTheTruthAndIsTheNetItselfWhenOff) {
  const Window& w = tiny_window();
  nb::WindowLossOptions loss;
  const auto refined =
      nb::refined_pose_function(constant(w.truth), renderer_depth(), w.K, loss, preset_options(GetParam()))(w.images);
  const auto [t, r] = errors(refined, w.truth);
  // The objective's minimum under exact depth is the true motion, to the renderer's rounding.
  EXPECT_LT(t.max().item<double>(), 0.03) << t;
  EXPECT_LT(r.max().item<double>(), 1e-3) << r;

  nb::PoseRefinementOptions off = preset_options(GetParam());
  off.levels.clear();
  const auto start = perturbed(w.truth);
  EXPECT_TRUE(
      torch::equal(nb::refined_pose_function(constant(start), renderer_depth(), w.K, loss, off)(w.images), start));
  off = preset_options(GetParam());
  off.iterations = 0;
  EXPECT_TRUE(
      torch::equal(nb::refined_pose_function(constant(start), renderer_depth(), w.K, loss, off)(w.images), start));
}

INSTANTIATE_TEST_SUITE_P(Methods, PoseRefinement, ::testing::Values("direct", "adam"));

// Frames 1 and 2 of the window 1.25x and 0.8x as bright (an exposure change): the direct alignment's affine
// brightness keeps every edge at the motion.
TEST(PoseRefinementDirect, RecoversTheMotionThroughAnExposureChange) {
  const Window& w = tiny_window();
  auto images = w.images.clone();
  images.narrow(1, 3, 3).mul_(1.25).clamp_(0, 1);
  images.narrow(1, 6, 3).mul_(0.8);
  nb::WindowLossOptions loss;
  const auto refined =
      nb::refined_pose_function(constant(perturbed(w.truth)), renderer_depth(), w.K, loss, preset_options())(images);
  const auto [t, r] = errors(refined, w.truth);
  EXPECT_LT(t.max().item<double>(), 0.05) << t;
  EXPECT_LT(r.max().item<double>(), 2e-3) << r;
}

// The sequence path nb_infer takes: every distinct frame pair of the windows aligned once (the reverse window's
// identity starts are not aligned again), each frame's depth computed once, at the motion.
TEST(PoseRefinementDirect, SequenceWindowsAlignEachPairOnceToTheMotion) {
  const Window& w = tiny_window();
  std::vector<torch::Tensor> images(kFirst + kN, torch::zeros({3, kHeight, kWidth}));
  for (int i = 0; i < kN; ++i) images[static_cast<size_t>(kFirst + i)] = w.images[0].narrow(0, 3 * i, 3);
  // Two windows over the three frames: (10, 11, 12) and its reverse (12, 11, 10) share every pair.
  std::vector<nb::WindowEdge> edges;
  const auto start = perturbed(w.truth);
  const auto T = nb::torch_geo::pose_vec_to_matrix(start[0]).to(torch::kFloat64);
  const auto pairs = nb::pose_edges(kN);
  for (size_t e = 0; e < pairs.size(); ++e)
    edges.push_back(
        {kFirst, kFirst + pairs[e].first, kFirst + pairs[e].second, nb::tensor_to_pose(T[static_cast<int64_t>(e)])});
  for (size_t e = 0; e < pairs.size(); ++e)
    edges.push_back({kFirst + 2, edges[e].from, edges[e].to, nb::Pose::Identity()});
  int depth_calls = 0;
  const nb::DepthFunction depth = [&](const torch::Tensor& x) {
    ++depth_calls;
    std::vector<torch::Tensor> d;
    for (int64_t k = 0; k < x.size(0); ++k)
      for (int i = 0; i < kN; ++i)
        if (torch::equal(x[k], images[static_cast<size_t>(kFirst + i)])) d.push_back(w.depth[i]);
    EXPECT_EQ(d.size(), static_cast<size_t>(x.size(0)));
    return torch::stack(d);
  };
  const auto truth_T = nb::torch_geo::pose_vec_to_matrix(w.truth[0]).to(torch::kFloat64);
  nb::RefinementTiming timing;
  const auto refined =
      nb::refine_window_edges(edges, images, depth, w.K_matrix, preset_options().direct(), torch::kCPU, &timing);
  EXPECT_EQ(timing.pairs, pairs.size());
  EXPECT_EQ(timing.depth_frames, static_cast<size_t>(kN));
  EXPECT_EQ(depth_calls, 1);
  ASSERT_EQ(refined.size(), edges.size());
  for (size_t e = 0; e < refined.size(); ++e) {
    const auto [i, j] = pairs[e % pairs.size()];
    const nb::Pose truth = nb::tensor_to_pose(truth_T[static_cast<int64_t>(e % pairs.size())]);
    const nb::Pose err = refined[e].T_to_from.inverse() * truth;
    EXPECT_LT(err.translation().norm(), 0.05 * truth.translation().norm()) << "edge " << i << j;
  }
}

// Forty frames cycling through the window's three (frame k shows frame k % 3): the 38 consecutive windows hold
// 154 distinct pairs, three chunks of alignment, every frame's depth computed once across them and every
// pair at the motion of its frames.
TEST(PoseRefinementDirect, ChunksOfALongSequenceKeepEachFramesDepthOnce) {
  const Window& w = tiny_window();
  constexpr int kFrames = 40;
  std::vector<torch::Tensor> images;
  for (int k = 0; k < kFrames; ++k) images.push_back(w.images[0].narrow(0, 3 * (k % kN), 3));
  const auto truth_T = nb::torch_geo::pose_vec_to_matrix(w.truth[0]).to(torch::kFloat64);
  const auto pairs = nb::pose_edges(kN);
  const auto truth = [&](int from, int to) {
    for (size_t e = 0; e < pairs.size(); ++e)
      if (pairs[e].first == from % kN && pairs[e].second == to % kN)
        return nb::tensor_to_pose(truth_T[static_cast<int64_t>(e)]);
    ADD_FAILURE() << "no edge " << from << " -> " << to;
    return nb::Pose::Identity();
  };
  std::vector<nb::WindowEdge> edges;
  for (const auto& window : nb::consecutive_windows(kFrames, kN))
    for (const auto& [i, j] : pairs) {
      const int from = window[static_cast<size_t>(i)], to = window[static_cast<size_t>(j)];
      nb::Pose start = truth(from, to);
      start.translation() *= 0.7;  // the net's short motion
      edges.push_back({window.front(), from, to, start});
    }
  const nb::DepthFunction depth = [&](const torch::Tensor& x) {
    std::vector<torch::Tensor> d;
    for (int64_t k = 0; k < x.size(0); ++k)
      for (int i = 0; i < kN; ++i)
        if (torch::equal(x[k], images[static_cast<size_t>(i)])) d.push_back(w.depth[i]);
    return torch::stack(d);
  };
  nb::RefinementTiming timing;
  const auto refined =
      nb::refine_window_edges(edges, images, depth, w.K_matrix, preset_options().direct(), torch::kCPU, &timing);
  EXPECT_EQ(timing.pairs, 4u * (kFrames - 2) + 2);  // (t, t+1) both ways for t < 39, (t, t+2) both ways for t < 38
  EXPECT_EQ(timing.depth_frames, static_cast<size_t>(kFrames));
  ASSERT_EQ(refined.size(), edges.size());
  for (const nb::WindowEdge& e : refined) {
    const nb::Pose T = truth(e.from, e.to);
    EXPECT_LT((e.T_to_from.inverse() * T).translation().norm(), 0.05 * T.translation().norm())
        << e.from << " -> " << e.to;
  }
}

// Key-frame tracking (nb/refine/keyframe_tracking.h) on seven consecutive frames of the tiny world with the
// renderer's depth, a key-frame every 3: the depth net on frames 0 and 3 only, one alignment per frame, every
// frame's edge from its key-frame at the renderer's motion although the net's steps are 0.7x long and turned.
TEST(KeyframeTracking, AlignsEveryFrameToItsKeyframeAtTheMotion) {
  constexpr int kFrames = 7, kEvery = 3;
  const std::string root = nb::test::temp_dir("keyframe_tracking_data");
  nb::test::write_tiny_sequence(root);
  const nb::KittiSequence seq(root, "00");
  const auto all = nb::sequence_tensors(seq, 2, kFirst + kFrames, kWidth, kHeight);
  const std::vector<torch::Tensor> images(all.begin() + kFirst, all.end());
  std::vector<nb::Pose> T_world(seq.poses().begin() + kFirst, seq.poses().begin() + kFirst + kFrames);
  const auto truth = [&](int from, int to) {
    return T_world[static_cast<size_t>(to)].inverse() * T_world[static_cast<size_t>(from)];
  };
  std::vector<nb::WindowEdge> net;
  const nb::Pose turn = nb::se3::exp((nb::Vec6() << 0, 0, 0, 0, 0.01, 0).finished());
  for (const auto& window : nb::consecutive_windows(kFrames, kN))
    for (const auto& [i, j] : nb::pose_edges(kN)) {
      const int from = window[static_cast<size_t>(i)], to = window[static_cast<size_t>(j)];
      nb::Pose start = turn * truth(from, to);
      start.translation() *= 0.7;
      net.push_back({window.front(), from, to, start});
    }
  std::vector<int> depth_frames;
  const nb::DepthFunction depth = [&](const torch::Tensor& x) {
    std::vector<torch::Tensor> d;
    for (int64_t k = 0; k < x.size(0); ++k)
      for (int f = 0; f < kFrames; ++f)
        if (torch::equal(x[k], images[static_cast<size_t>(f)])) {
          depth_frames.push_back(f);
          const cv::Mat m = seq.depth(2, kFirst + f, kWidth, kHeight);
          const auto t =
              torch::from_blob(const_cast<float*>(m.ptr<float>()), {1, kHeight, kWidth}, torch::kFloat32).clone();
          d.push_back(t.masked_fill(t <= 0, 80.0f));
        }
    return torch::stack(d);
  };
  nb::KeyframeTrackingOptions tracking;
  tracking.every = kEvery;
  nb::RefinementTiming timing;
  const auto edges = nb::track_keyframes(net, images, depth, tiny_window().K_matrix, preset_options().direct(),
                                         tracking, torch::kCPU, &timing);
  EXPECT_EQ(depth_frames, (std::vector<int>{0, 3}));
  EXPECT_EQ(timing.pairs, static_cast<size_t>(kFrames - 1));
  ASSERT_EQ(edges.size(), static_cast<size_t>(kFrames - 1));
  for (int j = 1; j < kFrames; ++j) {
    const nb::WindowEdge& e = edges[static_cast<size_t>(j - 1)];
    EXPECT_EQ(e.from, nb::keyframe_of(j, kEvery));
    EXPECT_EQ(e.to, j);
    const nb::Pose T = truth(e.from, e.to), err = e.T_to_from.inverse() * T;
    EXPECT_LT(err.translation().norm(), 0.05 * T.translation().norm()) << e.from << " -> " << e.to;
    EXPECT_LT(Eigen::AngleAxisd(err.linear()).angle(), 2e-3) << e.from << " -> " << e.to;
  }
  tracking.every = 0;
  EXPECT_THROW(
      nb::track_keyframes(net, images, depth, tiny_window().K_matrix, preset_options().direct(), tracking, torch::kCPU),
      nb::Error);
}

// The motion rule on a drive of 1 m a frame: straight, a stop, a 90-degree turn at 9 degrees a frame, straight.
TEST(KeyframeTracking, TheMotionRuleMakesNoKeyframeAtAStopAndSeveralInATurn) {
  std::vector<nb::Pose> steps{nb::Pose::Identity()};  // steps[j] = T_j_{j-1}; steps[0] unused
  const auto forward = [](double metres, double yaw_deg) {
    nb::Pose T_prev_j = nb::Pose::Identity();
    T_prev_j.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T_prev_j.translation() = Eigen::Vector3d(0, 0, metres);
    return T_prev_j.inverse();
  };
  for (int j = 1; j <= 10; ++j) steps.push_back(forward(1.0, 0));   // frames 1-10 straight
  for (int j = 11; j <= 30; ++j) steps.push_back(forward(0.0, 0));  // 11-30 stopped
  for (int j = 31; j <= 40; ++j) steps.push_back(forward(1.0, 9));  // 31-40 turning
  for (int j = 41; j <= 50; ++j) steps.push_back(forward(1.0, 0));  // 41-50 straight
  nb::KeyframeTrackingOptions tracking;
  tracking.distance_m = 3.0;
  tracking.angle_deg = 5.0;
  const std::vector<int> kf = nb::choose_keyframes(steps, tracking);
  const auto count = [&](int first, int last) {
    return std::count_if(kf.begin(), kf.end(), [&](int k) { return k >= first && k <= last; });
  };
  EXPECT_EQ(kf.front(), 0);
  EXPECT_TRUE(std::is_sorted(kf.begin(), kf.end()));
  EXPECT_EQ(count(1, 10), 3);   // 3, 6, 9: every 3 m
  EXPECT_EQ(count(11, 30), 0);  // the stop adds no motion
  EXPECT_GE(count(31, 40), 9);  // 9 degrees a frame passes 5 at every frame but the first
  EXPECT_EQ(count(41, 49), 3);  // the straight again (frame 50, the last, is never a key-frame)
  EXPECT_EQ(std::count(kf.begin(), kf.end(), 50), 0);
  // The fixed rule ignores the motion.
  tracking = nb::KeyframeTrackingOptions{};
  EXPECT_EQ(nb::choose_keyframes(steps, tracking).size(), 13u);  // 0, 4, ..., 48
}
