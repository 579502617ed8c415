#include "train/validation.h"

#include <filesystem>

#include <torch/nn/functional/upsampling.h>

#include <algorithm>
#include <cmath>

#include "nb/base/error.h"
#include "nb/models/eval_mode.h"
#include "nb/models/pose_windows.h"
#include "nb/torch/geometry.h"
#include "nb/torch/window_dataset.h"

namespace nb {
namespace {

size_t frames_scored(const KittiSequence& seq, const ValidationInput& in) {
  const size_t n = seq.size();
  return in.max_frames > 0 ? std::min(n, static_cast<size_t>(in.max_frames)) : n;
}

}  // namespace

void check_validation_sequence(const KittiSequence& seq, const ValidationInput& in) {
  if (!seq.has_poses())
    fail("sequence ", seq.dir(), ": no ground truth (poses/", seq.name(),
         ".txt beside sequences/); validating it needs "
         "it (data.val_sequences / data.select_sequences)");
  for (size_t t = 0; t < frames_scored(seq, in); ++t) {
    const std::string image = seq.image_path(in.left_camera, t);
    if (!std::filesystem::is_regular_file(image))
      fail(image, ": image not found (frame ", t, " of validation sequence ", seq.name(), ")");
  }
}

PoseFunction nets_pose_function(DepthNet& depth, PoseNet& pose, const KittiSequence& seq, int camera, int width,
                                int height, const WindowLossOptions& loss, const PoseRefinementOptions& refine) {
  const auto& o = depth->options();
  return refined_pose_function([pose](const torch::Tensor& x) mutable { return pose->forward(x); },
                               [depth, o](const torch::Tensor& x) mutable {
                                 return disp_to_depth(depth->forward(x)[0], o.min_depth, o.max_depth);
                               },
                               intrinsics_tensor(seq.camera(camera, width, height).K()), loss, refine);
}

std::vector<Pose> pose_net_trajectory(DepthNet& depth, PoseNet& pose, const KittiSequence& seq,
                                      const ValidationInput& in) {
  const size_t n = frames_scored(seq, in);
  if (n < static_cast<size_t>(in.window))
    fail("sequence ", seq.name(), " has ", n, " frames, fewer than one window of ", in.window);
  // Each frame loaded once; windows overlap by N-1 frames.
  const std::vector<torch::Tensor> frames = sequence_tensors(seq, in.left_camera, n, in.width, in.height);
  EvalMode eval(*pose), eval_depth(*depth);
  const PoseFunction net =
      nets_pose_function(depth, pose, seq, in.left_camera, in.width, in.height, in.loss, in.refine);
  return chain_window_odometry(
      predict_window_edges(net, consecutive_windows(static_cast<int>(n), in.window), frames, in.device), in.window);
}

std::vector<Pose> zero_motion_trajectory(size_t frames) { return std::vector<Pose>(frames, Pose::Identity()); }

std::vector<Pose> constant_velocity_trajectory(const std::vector<Pose>& gt) {
  std::vector<Pose> traj{gt.empty() ? Pose::Identity() : gt.front()};
  if (gt.size() < 2) return traj;
  Vec6 mean = Vec6::Zero();
  for (size_t k = 1; k < gt.size(); ++k) mean += se3::log(se3::between(gt[k - 1], gt[k]));
  const Pose step = se3::exp(mean / static_cast<double>(gt.size() - 1));
  for (size_t k = 1; k < gt.size(); ++k) traj.push_back(traj.back() * step);
  return traj;
}

DepthErrors depth_errors(DepthNet& depth, const KittiSequence& seq, const ValidationInput& in) {
  namespace F = torch::nn::functional;
  DepthErrors out;
  if (in.depth_frames <= 0) return out;
  EvalMode eval(*depth);
  torch::NoGradGuard no_grad;
  const auto& o = depth->options();
  const size_t n = frames_scored(seq, in);
  const size_t count = std::min(n, static_cast<size_t>(in.depth_frames));
  std::vector<double> ratios;
  double abs_rel = 0, sq = 0, a1 = 0, pixels = 0;
  for (size_t k = 0; k < count; ++k) {
    const size_t t = count > 1 ? k * (n - 1) / (count - 1) : 0;
    if (!seq.has_depth(in.left_camera, t)) continue;
    const cv::Mat gt_m = seq.depth(in.left_camera, t);  // CV_32F metres, 0 = none
    const auto gt = torch::from_blob(gt_m.data, {gt_m.rows, gt_m.cols}, torch::kFloat32).clone();
    const auto img =
        image_to_tensor(seq.image(in.left_camera, t, true, in.width, in.height)).unsqueeze(0).to(in.device);
    const auto disp = depth->forward(img)[0];
    const auto pred_small = disp_to_depth(disp, o.min_depth, o.max_depth);
    const auto pred = F::interpolate(pred_small, F::InterpolateFuncOptions()
                                                     .size(std::vector<int64_t>{gt_m.rows, gt_m.cols})
                                                     .mode(torch::kBilinear)
                                                     .align_corners(false))
                          .squeeze()
                          .to(torch::kCPU);
    const auto mask = (gt > o.min_depth) & (gt < o.max_depth);
    const auto g = gt.masked_select(mask), p = pred.masked_select(mask);
    if (g.numel() == 0) continue;
    abs_rel += ((p - g).abs() / g).sum().item<double>();
    sq += (p - g).pow(2).sum().item<double>();
    a1 += (torch::max(p / g, g / p) < 1.25).sum().item<double>();
    pixels += static_cast<double>(g.numel());
    ratios.push_back((g.median() / p.median()).item<double>());
    ++out.frames;
  }
  if (out.frames == 0) return out;
  out.abs_rel = abs_rel / pixels;
  out.rmse = std::sqrt(sq / pixels);
  out.a1 = a1 / pixels;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  out.median_ratio = ratios[ratios.size() / 2];
  return out;
}

SequenceValidation validate_sequence(DepthNet& depth, PoseNet& pose, const KittiSequence& seq,
                                     const ValidationInput& in) {
  if (!seq.has_poses())
    fail("validation sequence ", seq.name(), " has no ground-truth poses (", kitti_pose_path("<root>", seq.name()),
         ")");
  SequenceValidation v;
  v.sequence = seq.name();
  v.refined = in.refine.enabled();
  const auto est = pose_net_trajectory(depth, pose, seq, in);
  // The ground truth relative to its first frame, as the estimate starts at identity.
  const std::vector<Pose> gt =
      se3::relative_to_first({seq.poses().begin(), seq.poses().begin() + static_cast<std::ptrdiff_t>(est.size())});
  v.none = evaluate_odometry(gt, est);
  MetricOptions seven_dof;
  seven_dof.align = Alignment::seven_dof;
  v.seven_dof = evaluate_odometry(gt, est, seven_dof);
  v.zero_motion = evaluate_odometry(gt, zero_motion_trajectory(gt.size()));
  v.constant_velocity = evaluate_odometry(gt, constant_velocity_trajectory(gt));
  v.depth = depth_errors(depth, seq, in);
  v.motion = motion_probe(gt, est);
  v.trajectory = est;
  return v;
}

}  // namespace nb
