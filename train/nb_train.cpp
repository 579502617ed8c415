// nb_train: trains the depth and pose nets from scratch on KITTI-layout sequences (real or synthetic).
#include <CLI/CLI.hpp>
#include <iostream>

#include "nb/app/app.h"
#include "nb/config/config_reader.h"
#include "nb/torch/runtime.h"
#include "train/trainer.h"

int main(int argc, char** argv) {
  CLI::App cli("Train the NeuralBundler depth and pose nets (unsupervised, from scratch)");
  std::string config_path;
  std::vector<std::string> overrides;
  bool resume = false, validate_only = false;
  cli.add_option("config", config_path, "YAML config (configs/*.yaml)")->required();
  cli.add_option("--set", overrides, "Override a setting by its YAML key path, e.g. --set optim.lr=2e-4");
  cli.add_flag("--resume", resume, "Continue from <out_dir>/checkpoint.pt");
  cli.add_flag("--validate", validate_only, "Only score <out_dir>/checkpoint.pt on the val sequences");
  return nb::run_app(cli, argc, argv, [&] {
    YAML::Node root = nb::load_yaml_file(config_path);
    for (const auto& o : overrides) nb::apply_yaml_override(root, o);
    const nb::TrainConfig config = nb::read_train_config(root, config_path);
    if (validate_only) {
      nb::validate_checkpoint(config);
      return 0;
    }
    const nb::TrainResult r = nb::train(config, resume);
    return r.interrupted ? 128 + r.stop_signal : 0;  // 130 after Ctrl-C, 143 after SIGTERM
  }, nb::set_torch_threads);
}
