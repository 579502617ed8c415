// Pose-net learning probe (issue 4, turns): trains the pose net alone with the temporal term of the window
// objective against a fixed depth source (the renderer's depth or a checkpoint's depth net) on one
// KITTI-layout sequence with ground truth, and prints how the predicted yaw and forward motion of edge 01
// follow the truth (least-squares slope through 0 and correlation) every few steps. Slope 1 = learned.
#include <torch/optim/adam.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <random>

#include "bench/fixed_depth.h"
#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/eval/motion_probe.h"
#include "nb/geometry/euler.h"
#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/torch/window_dataset.h"
#include "nb/torch/window_loader.h"

int main(int argc, char** argv) {
  CLI::App cli("Pose-net learning probe: the pose net alone against a fixed depth source");
  std::string root, seq = "00", depth_source = "gt";
  int steps = 500, every = 50, batch = 4, width = 256, height = 64;
  unsigned seed = 1;
  double lr = 2e-4, rotation_scale = 0.1, translation_scale = 0.3, min_depth = 0.5, max_depth = 80;
  bool automask = false, min_reprojection = false, mirror_symmetric = false;
  std::vector<int> levels;
  std::vector<int> level_ends;
  std::vector<int> strides = {1};
  std::vector<int64_t> pose_widths = nb::PoseNetOptions{}.widths;
  cli.add_option("--root", root, "Dataset root (sequences/, poses/), e.g. runs/synth")->required();
  cli.add_option("--seq", seq, "Sequence with poses and (for --depth gt) depth_2/");
  cli.add_option("--depth", depth_source,
                 "gt (renderer depth; pixels without depth, the sky, at min-depth: they leave the loss), "
                 "gt-sky-far (the sky at max-depth) or a checkpoint folder (its depth net, frozen)");
  cli.add_option("--steps", steps)->check(CLI::PositiveNumber);
  cli.add_option("--every", every, "Print a row every this many steps")->check(CLI::PositiveNumber);
  cli.add_option("--batch", batch)->check(CLI::PositiveNumber);
  cli.add_option("--width", width);
  cli.add_option("--height", height);
  cli.add_option("--seed", seed, "Seed of the net and of the window sampling");
  cli.add_option("--lr", lr);
  cli.add_option("--rotation-scale", rotation_scale);
  cli.add_option("--translation-scale", translation_scale);
  cli.add_option("--min-depth", min_depth);
  cli.add_option("--max-depth", max_depth);
  cli.add_flag("--automask", automask, "Auto-masking in the temporal term");
  cli.add_flag("--min-reprojection", min_reprojection, "Per-pixel minimum reprojection");
  cli.add_flag("--mirror-symmetric", mirror_symmetric, "Mirror-symmetric pose net (model.pose_mirror_symmetric)");
  cli.add_option("--pose-widths", pose_widths, "The 7 convolutions' widths (model.pose_widths)")->expected(7);
  cli.add_option("--levels", levels, "Coarse-to-fine: image pyramid levels of the temporal term ...");
  cli.add_option("--level-ends", level_ends, "... each up to this step, then the input size");
  cli.add_option("--strides", strides, "Training windows' frame strides (data.strides); scored on stride 1");
  return nb::run_app(cli, argc, argv, [&] {
    if (levels.size() != level_ends.size()) nb::fail("--levels and --level-ends must have the same length");
    nb::WindowDatasetOptions data;
    data.root = root;
    data.sequences = {seq};
    data.width = width;
    data.height = height;
    const nb::WindowDataset windows(data);  // scored: consecutive frames, forward
    data.strides = strides;
    const nb::WindowDataset training(data);
    const nb::KittiSequence& sequence = windows.sequence_of(0);
    if (!sequence.has_poses()) nb::fail(root, ": sequence ", seq, " has no ground-truth poses");

    const std::vector<torch::Tensor> depth =
        nb::fixed_depth(sequence, depth_source, width, height, min_depth, max_depth);

    nb::PoseNetOptions po;
    po.rotation_scale = rotation_scale;
    po.translation_scale = translation_scale;
    po.mirror_symmetric = mirror_symmetric;
    po.widths = pose_widths;
    torch::manual_seed(seed);
    nb::PoseNet pose(po);
    torch::optim::Adam adam(pose->parameters(), torch::optim::AdamOptions(lr));
    nb::WindowLossOptions lo;
    lo.stereo = lo.cycle = lo.smoothness = 0;
    lo.min_depth = min_depth;
    lo.max_depth = max_depth;
    lo.automask = automask;
    lo.min_reprojection = min_reprojection;
    const int64_t N = data.window;

    const auto evaluate = [&] {
      torch::NoGradGuard no_grad;
      nb::LinearFit yaw, forward;
      for (size_t w = 0; w < windows.size(); w += 3) {
        const size_t f = windows.first_frame(w);
        const nb::Pose T_1_0 = sequence.poses()[f + 1].inverse() * sequence.poses()[f];
        const auto out = pose->forward(windows.get(w).frames.view({1, 3 * N, height, width}));
        yaw.add(nb::rotation_to_euler(T_1_0.linear()).y(), out[0][0][4].item<double>());  // edge 01, ry
        forward.add(T_1_0.translation().z(), out[0][0][2].item<double>());
      }
      return std::make_pair(yaw, forward);
    };
    // Yaw through the origin (its mean is 0); forward motion about the means, so that a constant speed
    // (the training mean whatever the images show) gives slope and correlation ~0 (nb/eval/motion_probe.h).
    std::printf(
        "| step | temporal loss | yaw slope | yaw corr | tz slope | tz corr | tz mean ratio "
        "|\n|---|---|---|---|---|---|---|\n");
    const auto row = [&](int step, double loss) {
      const auto [yaw, forward] = evaluate();
      std::printf("| %d | %.4f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", step, loss, yaw.slope_through_origin(),
                  yaw.correlation_through_origin(), forward.slope(), forward.correlation(), forward.mean_ratio());
      std::fflush(stdout);
    };
    row(0, 0);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<size_t> pick(0, training.size() - 1);
    double loss_sum = 0;
    for (int step = 1; step <= steps; ++step) {
      std::vector<nb::WindowSample> samples;
      std::vector<torch::Tensor> disps;
      for (int b = 0; b < batch; ++b) {
        const size_t w = pick(rng);
        samples.push_back(training.get(w));
        for (size_t f : training.frames_of(w)) disps.push_back(nb::depth_to_disp(depth[f], min_depth, max_depth));
      }
      const nb::WindowBatch b = nb::collate(samples);
      lo.temporal_level = 0;
      for (size_t k = levels.size(); k-- > 0;)
        if (step <= level_ends[k]) lo.temporal_level = levels[k];
      const auto poses = pose->forward(b.frames.view({batch, 3 * N, height, width}));
      const nb::WindowLoss loss = nb::window_loss(b, {torch::stack(disps)}, poses, lo);
      adam.zero_grad();
      loss.total.backward();
      adam.step();
      loss_sum += loss.total.item<double>();
      if (step % every == 0) {
        row(step, loss_sum / every);
        loss_sum = 0;
      }
    }
    return 0;
  });
}
