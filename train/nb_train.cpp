// nb_train: trains the depth and pose nets from scratch on KITTI-layout sequences (real or synthetic).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "nb/app/app.h"
#include "nb/config/config_reader.h"
#include "nb/torch/runtime.h"
#include "train/train_config.h"
#include "train/trainer.h"

int main(int argc, char** argv) {
  CLI::App cli("Train the NeuralBundler depth and pose nets (unsupervised, from scratch)");
  std::string config_path;
  std::vector<std::string> overrides;
  bool resume = false, validate_only = false;
  // Distributed: torchrun's variables, overridden by the flags (-1 / empty: not given).
  nb::DistributedOptions dist;
  int world_size = -1, rank = -1;
  std::string master;
  cli.add_option("config", config_path, "YAML config (configs/*.yaml)")->required();
  cli.add_option("--set", overrides, "Override a setting by its YAML key path, e.g. --set optim.lr=2e-4");
  cli.add_flag_callback(
      "--help-settings",
      [] {
        std::cout << nb::settings_markdown();
        throw CLI::Success();
      },
      "Print every config key with its type, default, range and meaning (docs/settings.md), then exit");
  cli.add_flag("--resume", resume, "Continue from <out_dir>/checkpoint.pt");
  cli.add_flag("--validate", validate_only, "Only score <out_dir>/checkpoint.pt on the val and select sequences");
  auto* group = cli.add_option_group("Distributed (also WORLD_SIZE, RANK, LOCAL_RANK, MASTER_ADDR, MASTER_PORT)");
  group->add_option("--world-size", world_size, "Number of processes (ranks) in the run")
      ->check(CLI::Range(1, 1 << 16));
  group->add_option("--rank", rank, "This process's rank, 0..world-size-1 (rank 0 saves, logs, validates)")
      ->check(CLI::Range(0, (1 << 16) - 1));
  group->add_option("--master", master, "host:port of rank 0's rendezvous");
  group->add_option("--backend", dist.backend, "auto (NCCL on CUDA where available, else Gloo), gloo or nccl");
  group->add_option("--dist-timeout", dist.timeout_s, "Seconds to wait for a rank to join or answer");
  return nb::run_app(
      cli, argc, argv,
      [&] {
        const nb::DistributedOptions env = nb::distributed_options_from_env();
        dist.world_size = world_size >= 0 ? world_size : env.world_size;
        dist.rank = rank >= 0 ? rank : env.rank;
        dist.local_rank = env.local_rank;
        dist.master_addr = env.master_addr;
        dist.master_port = env.master_port;
        if (!master.empty()) {
          const auto colon = master.rfind(':');
          if (colon == std::string::npos || colon == 0) nb::fail("--master must be host:port, got '", master, "'");
          dist.master_addr = master.substr(0, colon);
          const std::string port = master.substr(colon + 1);
          if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
            nb::fail("--master must be host:port, got '", master, "'");
          dist.master_port = std::stoi(port);
        }
        nb::validate(dist);
        YAML::Node root = nb::load_yaml_file(config_path);
        for (const auto& o : overrides) nb::apply_yaml_override(root, o);
        const nb::TrainConfig config = nb::read_train_config(root, config_path);
        // The run writes its resolved config to out_dir/config.yaml; only a resume from that file itself, as it
        // is, would write the same text.
        std::error_code ec;
        const std::string written = (std::filesystem::path(config.out_dir) / "config.yaml").string();
        if (std::filesystem::equivalent(config_path, written, ec) && (!resume || !overrides.empty()))
          nb::fail(config_path, " is ", written,
                   ", which this run writes (its base: and --set resolved): copy it out first");
        if (validate_only) {
          if (dist.enabled()) nb::fail("--validate runs in one process (world size ", dist.world_size, " given)");
          nb::validate_checkpoint(config);
          return 0;
        }
        const nb::TrainResult r = nb::train(config, resume, dist);
        return r.interrupted ? 128 + r.stop_signal : 0;  // 130 after Ctrl-C, 143 after SIGTERM
      },
      nb::set_torch_threads);
}
