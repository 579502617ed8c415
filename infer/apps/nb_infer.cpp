// links: nb_infer_lib
// nb_infer: the paper's inference on one sequence: pose-net windows -> windowed pose graph, loop closing
// (bag of words + PnP on the depth net's depth), global SE(3) optimisation, trajectories and metrics.
#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <iostream>

#include "backend/place_recognition/vocabulary_io.h"
#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/optimizer.h"
#include "infer/loop_closing.h"
#include "infer/window_graph.h"
#include "nb/app/app.h"
#include "nb/app/error.h"
#include "nb/config/config_reader.h"
#include "nb/eval/metrics_report.h"
#include "nb/io/pose_io.h"
#include "nb/torch/runtime.h"
#include "nb/torch/window_dataset.h"
#include "train/checkpoint.h"
#include "train/train_config.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string checkpoint, data, seq, vocab, loops_config, out = "out/infer", device = "auto";
  std::string robust = "huber", init = "odometry";
  size_t frames = 0;
  nb::EdgeNoise local{0.05, 0.005}, loop{0.2, 0.01};
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int run(const Options& o) {
  const std::string config_path = (fs::path(o.checkpoint) / "config.yaml").string();
  const nb::TrainConfig cfg = nb::read_train_config(nb::load_yaml_file(config_path), config_path);
  const c10::Device device = nb::select_device(o.device, "--device");
  nb::DepthNet depth(cfg.depth);
  nb::PoseNet pose(cfg.pose);
  nb::load_checkpoint(o.checkpoint, depth, pose, nullptr);
  depth->to(device);
  pose->to(device);
  const nb::KittiSequence seq(o.data.empty() ? cfg.data.root : o.data, o.seq);
  const size_t n = o.frames > 0 ? std::min(o.frames, seq.size()) : seq.size();
  const int W = cfg.data.width, H = cfg.data.height, N = cfg.pose.window, cam = cfg.data.left_camera;
  std::cout << "nb_infer: sequence " << seq.dir() << ", " << n << " frames, window " << N << ", net input " << W << "x"
            << H << ", " << nb::describe_device(device) << "\n";

  // Front-end: every window through the pose net, the windowed pose graph.
  auto t0 = std::chrono::steady_clock::now();
  std::vector<torch::Tensor> frames(n);
  for (size_t t = 0; t < n; ++t) frames[t] = nb::image_to_tensor(seq.image(cam, t, true, W, H));
  const std::vector<nb::WindowEdge> edges = nb::predict_window_edges(pose, frames, device);
  nb::posegraph::PoseGraph graph = nb::build_window_graph(edges, N, o.local);
  const std::vector<nb::Pose> odometry = nb::posegraph::poses_in_id_order(graph);
  std::cout << "front-end: " << edges.size() << " window edges in " << seconds_since(t0) << " s\n";

  // Loop closing with metric depth from the depth net.
  std::vector<nb::place::Loop> loops;
  if (!o.vocab.empty()) {
    t0 = std::chrono::steady_clock::now();
    nb::place::LoopDetectorConfig lc;
    if (!o.loops_config.empty()) lc = nb::place::load_loop_detector_config(o.loops_config);
    const nb::place::Vocabulary vocabulary = nb::place::load_vocabulary(o.vocab);
    nb::LoopClosingInput in;
    in.camera = cam;
    in.net_width = W;
    in.net_height = H;
    in.frames = n;
    in.device = device;
    int non_metric = 0;
    loops = nb::detect_loops(seq, depth, vocabulary, lc, in, &non_metric);
    nb::add_loop_edges(graph, loops, o.loop);
    std::cout << "loop closing: " << loops.size() << " loops (" << non_metric << " without metric pose skipped) in "
              << seconds_since(t0) << " s\n";
  }
  nb::posegraph::write_g2o((fs::path(o.out) / "graph.g2o").string(), graph);

  // Back-end: global SE(3) pose graph.
  nb::posegraph::OptimizerOptions oo;
  oo.init = nb::posegraph::parse_initialisation(o.init);
  oo.robust = nb::posegraph::parse_robust_kernel(o.robust);
  oo.reject_outlier_loops = oo.robust != nb::posegraph::RobustKernel::none;
  oo.threads = nb::app_threads();
  const nb::posegraph::OptimizerReport report = nb::posegraph::optimize(graph, oo);
  const std::vector<nb::Pose> optimised = nb::posegraph::poses_in_id_order(graph);
  std::cout << "back-end: chi2 " << report.initial_chi2 << " -> " << report.final_chi2 << " in " << report.iterations
            << " iterations, " << report.time_s << " s (" << report.termination << "), "
            << report.rejected_loops.size() << " loops rejected\n";

  nb::write_kitti_poses((fs::path(o.out) / "odometry.txt").string(), odometry);
  nb::write_kitti_poses((fs::path(o.out) / "optimised.txt").string(), optimised);
  nb::place::write_loops((fs::path(o.out) / "loops.txt").string(), loops);
  if (seq.has_poses()) {
    const std::vector<nb::Pose> gt(seq.poses().begin(), seq.poses().begin() + static_cast<long>(n));
    std::vector<std::pair<std::string, nb::OdometryMetrics>> rows;
    for (const auto align : {nb::Alignment::none, nb::Alignment::seven_dof}) {
      nb::MetricOptions mo;
      mo.align = align;
      const std::string suffix = align == nb::Alignment::none ? "" : "+7dof";
      rows.emplace_back("odom" + suffix, nb::evaluate_odometry(gt, odometry, mo));
      rows.emplace_back("pgo" + suffix, nb::evaluate_odometry(gt, optimised, mo));
    }
    nb::print_metrics_table(std::cout, rows);
  }
  std::cout << "wrote odometry.txt, optimised.txt, loops.txt, graph.g2o to " << o.out << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Odometry + loop closing on one sequence with trained nets (the paper's inference)", "nb_infer"};
  Options o;
  cli.add_option("--checkpoint", o.checkpoint, "Training output folder (checkpoint.pt + config.yaml)")->required();
  cli.add_option("--data", o.data, "Dataset root (sequences/, poses/); default: the training config's data.root");
  cli.add_option("--seq", o.seq, "Sequence name, e.g. 09")->required();
  cli.add_option("--vocab", o.vocab, "ORB vocabulary (nb_vocab binary or DBoW2 text); without it no loop closing");
  cli.add_option("--loops-config", o.loops_config, "Loop detector YAML (configs/loops.yaml)");
  cli.add_option("--out", o.out, "Output folder");
  cli.add_option("--frames", o.frames, "Use only the first N frames (0 = all)");
  cli.add_option("--device", o.device, "cpu | cuda | auto")->check(CLI::IsMember({"cpu", "cuda", "auto"}));
  cli.add_option("--robust", o.robust, "Robust kernel on loop edges: none | huber | cauchy")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  cli.add_option("--init", o.init, "Pose graph initialisation: odometry | chordal")
      ->check(CLI::IsMember({"odometry", "chordal"}));
  cli.add_option("--local-sigma-t", o.local.trans_sigma_m, "Window edge translation sigma (m)")->check(CLI::PositiveNumber);
  cli.add_option("--local-sigma-r", o.local.rot_sigma_rad, "Window edge rotation sigma (rad)")->check(CLI::PositiveNumber);
  cli.add_option("--loop-sigma-t", o.loop.trans_sigma_m, "Loop edge translation sigma (m)")->check(CLI::PositiveNumber);
  cli.add_option("--loop-sigma-r", o.loop.rot_sigma_rad, "Loop edge rotation sigma (rad)")->check(CLI::PositiveNumber);
  return nb::run_app(cli, argc, argv, [&] { return run(o); }, nb::set_torch_threads);
}
