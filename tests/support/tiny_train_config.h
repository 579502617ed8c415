// configs/tiny.yaml on the tiny synthetic sequence (tiny_world.h), for in-process training tests.
// Header-only: only test groups that link nb_train_lib and nb_synth_lib use it.
#pragma once
#include <filesystem>
#include <string>

#include "nb/config/config_reader.h"
#include "support/tiny_world.h"
#include "train/train_config.h"

namespace nb::test {

// The tiny preset with its sequence written to dir/data, training into dir/run.
inline nb::TrainConfig tiny_train_config(const std::string& dir) {
  write_tiny_sequence(dir + "/data");
  const auto config_path =
      std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "configs" / "tiny.yaml";
  YAML::Node root = nb::load_yaml_file(config_path.string());
  nb::apply_yaml_override(root, "data.root=" + dir + "/data");
  nb::apply_yaml_override(root, "out_dir=" + dir + "/run");
  return nb::read_train_config(root, config_path.string());
}

}  // namespace nb::test
