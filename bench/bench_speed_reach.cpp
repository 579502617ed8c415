// Where the temporal term puts the forward speed (issue 14): on consecutive frame pairs of a sequence with
// ground truth, against a fixed depth source, the objective of the pair (edges 01 and 10: the true rotation,
// the true translation scaled by k) over a range of k at each pyramid level, and its minimum k per pair by
// true speed. k* = 1 at every speed: the term knows the speed and a net that compresses it under-fits; k*
// falling with speed: the term itself pulls fast frames short.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

#include "bench/fixed_depth.h"
#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/eval/motion_probe.h"
#include "nb/geometry/euler.h"
#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/torch/window_dataset.h"
#include "nb/torch/window_loader.h"

namespace {

torch::Tensor pose_vector(const nb::Pose& T_to_from, double k) {
  const Eigen::Vector3d t = k * T_to_from.translation(), e = nb::rotation_to_euler(T_to_from.linear());
  return torch::tensor({t.x(), t.y(), t.z(), e.x(), e.y(), e.z()}, torch::kFloat32);
}

// The minimum of samples y(x) on a uniform grid, refined by the parabola through it and its neighbours.
double refined_minimum(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t i = std::min_element(y.begin(), y.end()) - y.begin();
  if (i == 0 || i + 1 == y.size()) return x[i];
  const double curvature = y[i - 1] - 2 * y[i] + y[i + 1];
  if (curvature <= 0) return x[i];
  return x[i] + 0.5 * (x[1] - x[0]) * (y[i - 1] - y[i + 1]) / curvature;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("The temporal term's optimum forward speed against the truth, per speed and pyramid level");
  std::string root, seq = "10", depth_source = "gt-sky-far";
  int width = 256, height = 64, every = 2;
  double min_depth = 0.5, max_depth = 80, k_min = 0.5, k_max = 1.5, k_step = 0.05;
  std::vector<int> levels = {0, 1, 2, 3};
  std::vector<double> bins = {0.5, 0.7, 0.85, 1.0, 1.2, 1.6};
  cli.add_option("--root", root, "Dataset root (sequences/, poses/), e.g. runs/synth")->required();
  cli.add_option("--seq", seq, "Sequence with poses (and depth_2/ for --depth gt*)");
  cli.add_option("--depth", depth_source, "gt, gt-sky-far or a checkpoint folder (its depth net), as bench_pose_probe");
  cli.add_option("--width", width);
  cli.add_option("--height", height);
  cli.add_option("--every", every, "Score every this many frame pairs")->check(CLI::PositiveNumber);
  cli.add_option("--min-depth", min_depth);
  cli.add_option("--max-depth", max_depth);
  cli.add_option("--levels", levels, "Pyramid levels of the temporal term (2^level times smaller)");
  cli.add_option("--k-min", k_min, "Smallest translation scale tried");
  cli.add_option("--k-max", k_max, "Largest translation scale tried");
  cli.add_option("--k-step", k_step, "Step of the translation scales")->check(CLI::PositiveNumber);
  cli.add_option("--bins", bins, "Edges of the true-speed bins (m/frame)");
  return nb::run_app(cli, argc, argv, [&] {
    if (!(k_min > 0 && k_max > k_min)) nb::fail("--k-min and --k-max: need 0 < k-min < k-max");
    if (bins.size() < 2 || !std::is_sorted(bins.begin(), bins.end()))
      nb::fail("--bins: need at least two ascending edges");
    torch::NoGradGuard no_grad;
    nb::WindowDatasetOptions data;
    data.root = root;
    data.sequences = {seq};
    data.width = width;
    data.height = height;
    data.window = 2;
    const nb::WindowDataset pairs(data);
    const nb::KittiSequence& sequence = pairs.sequence_of(0);
    if (!sequence.has_poses()) nb::fail(root, ": sequence ", seq, " has no ground-truth poses");
    std::vector<torch::Tensor> disp;  // [1, H, W] per frame
    for (const auto& d : nb::fixed_depth(sequence, depth_source, width, height, min_depth, max_depth))
      disp.push_back(nb::depth_to_disp(d, min_depth, max_depth));
    std::vector<double> ks;
    for (double k = k_min; k <= k_max + 1e-9; k += k_step) ks.push_back(k);

    nb::WindowLossOptions lo;
    lo.stereo = lo.cycle = lo.smoothness = 0;
    lo.min_depth = min_depth;
    lo.max_depth = max_depth;
    std::printf(
        "%s %s, depth %s, %zu scales k in [%.2f, %.2f]: k* = the objective's minimum, speed* = k* x true speed\n",
        root.c_str(), seq.c_str(), depth_source.c_str(), ks.size(), k_min, k_max);
    std::printf("| level | size | pairs | speed* slope (corr) | mean speed* / true |");
    for (size_t b = 0; b + 1 < bins.size(); ++b) std::printf(" k* at [%.2f, %.2f) m/frame |", bins[b], bins[b + 1]);
    std::printf("\n|---|---|---|---|---|");
    for (size_t b = 0; b + 1 < bins.size(); ++b) std::printf("---|");
    std::printf("\n");
    for (const int level : levels) {
      lo.temporal_level = level;
      nb::LinearFit fit;
      std::vector<std::vector<double>> k_in_bin(bins.size() - 1);
      for (size_t w = 0; w < pairs.size(); w += every) {
        const size_t f = pairs.first_frame(w);
        const nb::Pose T_1_0 = sequence.poses()[f + 1].inverse() * sequence.poses()[f];
        const double speed = T_1_0.translation().norm();
        const nb::WindowBatch b = nb::collate({pairs.get(w)});
        const std::vector<torch::Tensor> disps = {torch::stack({disp[f], disp[f + 1]})};
        std::vector<double> loss;
        for (const double k : ks) {
          const auto poses = torch::stack({pose_vector(T_1_0, k), pose_vector(T_1_0.inverse(), k)}).unsqueeze(0);
          loss.push_back(nb::window_loss(b, disps, poses, lo).total.item<double>());
        }
        const double k_best = refined_minimum(ks, loss);
        fit.add(speed, k_best * speed);
        for (size_t i = 0; i + 1 < bins.size(); ++i)
          if (speed >= bins[i] && speed < bins[i + 1]) k_in_bin[i].push_back(k_best);
      }
      std::printf("| %d | %dx%d | %zu | %.3f (%.3f) | %.3f |", level, width >> level, height >> level, fit.count(),
                  fit.slope(), fit.correlation(), fit.mean_ratio());
      for (auto& k : k_in_bin) {
        if (k.empty()) {
          std::printf(" - |");
          continue;
        }
        std::nth_element(k.begin(), k.begin() + k.size() / 2, k.end());
        std::printf(" %.3f (n %zu) |", k[k.size() / 2], k.size());
      }
      std::printf("\n");
      std::fflush(stdout);
    }
    return 0;
  });
}
