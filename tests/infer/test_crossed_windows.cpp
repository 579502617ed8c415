// The crossed loop windows on the real KITTI ground truth: a pose function that returns the exact
// relative motions of whatever frames it is shown gives loop edges with zero error, joining the two places.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "infer/crossed_windows.h"
#include "nb/geometry/euler.h"
#include "nb/geometry/so3.h"
#include "nb/io/pose_io.h"
#include "nb/models/pose_windows.h"
#include "support/test_data.h"

namespace {

// Frame t's image is a constant t, so the pose function can tell which frames a window holds.
std::vector<torch::Tensor> index_images(size_t n) {
  std::vector<torch::Tensor> images;
  for (size_t t = 0; t < n; ++t) images.push_back(torch::full({3, 2, 2}, static_cast<double>(t), torch::kFloat64));
  return images;
}

// The exact [tx, ty, tz, rx, ry, rz] of T_to_from for every edge of each shown window.
nb::PoseFunction perfect_pose_net(const std::vector<nb::Pose>& T_world_cam, int N) {
  return [=](const torch::Tensor& windows) {
    const int64_t B = windows.size(0);
    auto out = torch::zeros({B, N * (N - 1), 6}, torch::kFloat64);
    for (int64_t b = 0; b < B; ++b) {
      int e = 0;
      for (const auto& [from, to] : nb::pose_edges(N)) {
        const auto frame = [&](int k) { return static_cast<size_t>(windows[b][3 * k][0][0].item<double>()); };
        const nb::Pose T = T_world_cam[frame(to)].inverse() * T_world_cam[frame(from)];
        const Eigen::Vector3d r = nb::rotation_to_euler(T.linear());
        for (int k = 0; k < 3; ++k) {
          out[b][e][k] = T.translation()[k];
          out[b][e][3 + k] = r[k];
        }
        ++e;
      }
    }
    return out;
  };
}

TEST(CrossedWindows, FramesAsThePaperCrossesThem) {
  EXPECT_EQ(nb::crossed_windows(10, 500, 3), (std::vector<std::vector<int>>{{10, 499, 498}, {500, 9, 8}}));
  EXPECT_EQ(nb::crossed_windows(1, 500, 3), (std::vector<std::vector<int>>{{1, 499, 498}}));  // no frame -1
}

TEST(CrossedWindows, PerfectEdgesOnKittiGroundTruthHaveZeroLoopError) {
  NB_REQUIRE_SHARED_DATA();
  // KITTI 00 revisits its start: frames ~0-10 are seen again around 4450.
  auto gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  for (auto& p : gt) p.linear() = nb::so3::project_to_rotation(p.linear());
  const int a = 5, b = 4455;
  for (int N : {2, 3, 5}) {
    const auto windows = nb::crossed_windows(a, b, N);
    ASSERT_EQ(windows.size(), 2u);
    const auto edges =
        nb::predict_window_edges(perfect_pose_net(gt, N), windows, index_images(gt.size()), c10::Device(c10::kCPU));
    ASSERT_EQ(edges.size(), 2u * N * (N - 1));
    const auto loop = nb::crossed_loop_edges(edges, nb::Mat6::Identity());
    ASSERT_EQ(loop.size(), 2u * 2 * (N - 1)) << "N " << N;  // each window: its first frame with the others, both ways
    for (const auto& e : loop) {
      EXPECT_EQ(e.kind, nb::posegraph::EdgeKind::loop);
      EXPECT_GT(std::abs(e.from - e.to), 4000) << "a loop edge joins the two places";
      const nb::Pose truth = gt[static_cast<size_t>(e.from)].inverse() * gt[static_cast<size_t>(e.to)];
      EXPECT_LT(nb::se3::log(e.T_from_to.inverse() * truth).norm(), 1e-6) << e.from << " -> " << e.to;
    }
    // The revisit is near: the true loop edges are short (KITTI 00's return to its start).
    EXPECT_LT((gt[a].translation() - gt[b].translation()).norm(), 10.0);
  }
}

// The refinement's starts from a loop pose: exact on exact odometry and an exact loop pose, and a loop pose
// off by a known motion moves every joining edge by that motion (none comes from the net).
TEST(CrossedWindows, EdgesFromTheLoopPoseComposeItWithTheOdometry) {
  NB_REQUIRE_SHARED_DATA();
  auto gt = nb::read_kitti_poses(nb::test::shared_data("kitti/poses/00.txt"));
  for (auto& p : gt) p.linear() = nb::so3::project_to_rotation(p.linear());
  const int a = 5, b = 4455, N = 3;
  const nb::Pose T_a_b = gt[a].inverse() * gt[b];
  const auto edges = nb::crossed_edges_from_loop_pose(a, b, T_a_b, gt, N);
  ASSERT_EQ(edges.size(), 2u * 2 * (N - 1));
  for (const auto& e : edges) {
    EXPECT_TRUE(nb::joins_crossed_places(e));
    const nb::Pose truth = gt[static_cast<size_t>(e.to)].inverse() * gt[static_cast<size_t>(e.from)];
    EXPECT_LT(nb::se3::log(e.T_to_from.inverse() * truth).norm(), 1e-6) << e.from << " -> " << e.to;
  }
  nb::Vec6 off;
  off << 0.5, 0, -0.3, 0, 0.02, 0;
  const auto shifted = nb::crossed_edges_from_loop_pose(a, b, T_a_b * nb::se3::exp(off), gt, N);
  for (size_t k = 0; k < edges.size(); ++k) {
    const nb::Pose d = edges[k].T_to_from.inverse() * shifted[k].T_to_from;  // in the earlier side's or later's frame
    EXPECT_NEAR(nb::so3::angle(d.linear()), 0.02, 1e-9);
    EXPECT_GT(d.translation().norm(), 0.1);
  }
}

}  // namespace
