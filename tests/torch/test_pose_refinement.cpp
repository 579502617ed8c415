// Test-time pose refinement (nb/losses/pose_refinement.h) against the renderer's truth: frames, depth and
// poses of the tiny synthetic world, the start perturbed as the pose net errs (motion too short, a yaw off).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "nb/data/kitti_sequence.h"
#include "nb/geometry/euler.h"
#include "nb/geometry/window_edges.h"
#include "nb/losses/pose_refinement.h"
#include "nb/torch/window_dataset.h"
#include "support/test_data.h"
#include "support/tiny_world.h"

namespace {

constexpr int kWidth = 128, kHeight = 64, kFirst = 10, kN = 3;

struct Window {
  torch::Tensor images;   // [1, 3N, H, W], the pose function's input
  torch::Tensor depth;    // [N, 1, H, W] the renderer's, metres (sky: far)
  torch::Tensor truth;    // [1, E, 6] T_j_i of every edge (i, j) as pose vectors
  torch::Tensor K;        // [3, 3] at (W, H)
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
      const auto t = torch::from_blob(const_cast<float*>(d.ptr<float>()), {1, 1, kHeight, kWidth}, torch::kFloat32).clone();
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
    out.K = nb::intrinsics_tensor(seq.camera(2, kWidth, kHeight).K());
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

nb::PoseRefinementOptions preset_options() {
  nb::PoseRefinementOptions o;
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
  return {(t - tt).norm(2, 2) / tt.norm(2, 2), std::get<0>((poses.narrow(2, 3, 3) - truth.narrow(2, 3, 3)).abs().max(2))};
}

}  // namespace

TEST(PoseRefinement, MovesAShortAndTurnedStartToTheRenderersMotion) {
  const Window& w = tiny_window();
  ASSERT_GT(w.truth.narrow(2, 0, 3).norm(2, 2).min().item<double>(), 0.3);  // the world moves: speeds to recover
  const auto start = perturbed(w.truth);
  nb::WindowLossOptions loss;
  const auto refine = nb::refined_pose_function(constant(start), renderer_depth(), w.K, loss, preset_options());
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

TEST(PoseRefinement, StaysAtTheTruthAndIsTheNetItselfWhenOff) {
  const Window& w = tiny_window();
  nb::WindowLossOptions loss;
  const auto refined = nb::refined_pose_function(constant(w.truth), renderer_depth(), w.K, loss, preset_options())(w.images);
  const auto [t, r] = errors(refined, w.truth);
  // The objective's minimum under exact depth is the true motion, to the renderer's rounding.
  EXPECT_LT(t.max().item<double>(), 0.03) << t;
  EXPECT_LT(r.max().item<double>(), 1e-3) << r;

  nb::PoseRefinementOptions off = preset_options();
  off.levels.clear();
  const auto start = perturbed(w.truth);
  EXPECT_TRUE(torch::equal(nb::refined_pose_function(constant(start), renderer_depth(), w.K, loss, off)(w.images), start));
  off = preset_options();
  off.iterations = 0;
  EXPECT_TRUE(torch::equal(nb::refined_pose_function(constant(start), renderer_depth(), w.K, loss, off)(w.images), start));
}
