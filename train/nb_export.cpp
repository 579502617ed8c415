// nb_export: a training checkpoint -> the TorchScript models nb_infer reads (pose_net.pt, depth_net.pt).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"
#include "nb/io/run_lock.h"
#include "nb/models/eval_mode.h"
#include "nb/torch/runtime.h"
#include "train/checkpoint.h"
#include "train/edge_calibration.h"
#include "train/model_export.h"
#include "train/train_config.h"
#include "train/validation.h"

namespace {

// The residuals of the edges nb_infer will use (refined as the config says: nb_infer --refine auto) on the
// training sequences.
nb::EdgeSigmas calibrated_sigmas(const nb::TrainConfig& cfg, nb::DepthNet& depth, nb::PoseNet& pose,
                                 nb::CalibrationInput calibration) {
  calibration.width = cfg.data.width;
  calibration.height = cfg.data.height;
  calibration.window = cfg.pose.window;
  calibration.camera = cfg.data.left_camera;
  std::vector<std::unique_ptr<nb::KittiSequence>> seqs;
  std::vector<const nb::KittiSequence*> views;
  for (const auto& name : cfg.train_sequences) {
    seqs.push_back(std::make_unique<nb::KittiSequence>(cfg.data.root, name));
    views.push_back(seqs.back().get());
  }
  nb::EvalMode eval(*pose), eval_depth(*depth);
  const auto net_for = [&](const nb::KittiSequence& seq) {
    return nb::nets_pose_function(depth, pose, seq, calibration.camera, calibration.width, calibration.height, cfg.loss,
                                  cfg.refine);
  };
  const nb::EdgeSigmas s = nb::calibrate_edge_sigmas(net_for, views, calibration);
  std::cout << "nb_export: edge sigmas from " << s.local_edges << " window edges and " << s.loop_edges
            << " crossed loop edges: local t " << s.local.head<3>().transpose() << " m, r "
            << s.local.tail<3>().transpose() << " rad; loop t " << s.loop.head<3>().transpose() << " m, r "
            << s.loop.tail<3>().transpose() << " rad\n";
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("Export trained nets as TorchScript modules for nb_infer and Python", "nb_export");
  std::string checkpoint, out;
  bool calibrate = false;
  nb::CalibrationInput calibration;
  cli.add_option("--checkpoint", checkpoint, "Training output folder (its checkpoint.pt)")->required();
  cli.add_option("--out", out, "Model folder to write pose_net.pt and depth_net.pt into")->required();
  cli.add_flag("--calibrate", calibrate,
               "Also write edge_sigmas.json: the residuals of the edges nb_infer uses (the pose net's, refined "
               "where the training config's refine section says so) on the training sequences (ground truth)");
  cli.add_option("--calibration-frames", calibration.max_frames,
                 "Frames per training sequence whose window edges --calibrate scores")
      ->check(CLI::PositiveNumber);
  cli.add_option("--calibration-loops", calibration.max_loops,
                 "Ground-truth revisits per training sequence for --calibrate")
      ->check(CLI::PositiveNumber);
  return nb::run_app(
      cli, argc, argv,
      [&] {
        // The config stored in the checkpoint, not config.yaml: a kill between their renames leaves that stale.
        const YAML::Node resolved = nb::read_checkpoint_config(checkpoint);
        const nb::TrainConfig cfg = nb::read_train_config(resolved, nb::checkpoint_path(checkpoint));
        nb::DepthNet depth(cfg.depth);
        nb::PoseNet pose(cfg.pose);
        const nb::TrainState state = nb::load_checkpoint_nets(checkpoint, depth, pose);
        // One export per folder at a time; the files land together or the old export stays: calibrate first (in
        // memory), then the nets and the sigmas, all carrying one export id that nb_infer checks.
        nb::create_output_dir(out);
        const nb::RunLock lock(out);
        std::vector<nb::NamedPath> outputs;
        for (const char* file : {"pose_net.pt", "depth_net.pt", "edge_sigmas.json"})
          outputs.push_back({"--out", (std::filesystem::path(out) / file).string()});
        nb::refuse_linked_outputs(outputs);
        nb::check_outputs({{"--checkpoint", nb::checkpoint_path(checkpoint)}}, outputs);
        if (const size_t n = nb::remove_stale_temporaries(out))
          std::cout << "nb_export: removed " << n << " temporary file(s) in " << out
                    << " left by an export that did not finish\n";
        const std::string export_id = nb::new_export_id();
        std::optional<nb::EdgeSigmas> sigmas;
        if (calibrate) sigmas = calibrated_sigmas(cfg, depth, pose, calibration);
        nb::export_models(depth, pose, {cfg.data.width, cfg.data.height}, nb::train_config_to_json(cfg), export_id,
                          out);
        const std::string sigmas_path = (std::filesystem::path(out) / "edge_sigmas.json").string();
        if (sigmas) {
          sigmas->export_id = export_id;
          nb::write_edge_sigmas(sigmas_path, *sigmas);
        } else if (std::filesystem::remove(sigmas_path)) {
          std::cout << "nb_export: removed " << sigmas_path << " (it calibrated the nets this export replaces)\n";
        }
        std::cout << "nb_export: step " << state.step << " of " << checkpoint << " -> " << out
                  << "/{pose_net.pt,depth_net.pt} (window " << cfg.pose.window << ", input " << cfg.data.width << "x"
                  << cfg.data.height << ")\n";
        return 0;
      },
      nb::set_torch_threads);
}
