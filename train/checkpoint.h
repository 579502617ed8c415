// Training checkpoints: depth net, pose net, Adam state, step and the torch RNG state in one archive,
// written atomically; the resolved config is written beside it as config.yaml.
#pragma once
#include <yaml-cpp/yaml.h>

#include <string>

#include <torch/optim/adam.h>

#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"

namespace nb {

struct TrainState {
  long long step = 0;  // optimiser steps done
};

// Writes <dir>/checkpoint.pt and <dir>/config.yaml (both atomically).
void save_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam& optimiser,
                     const TrainState& state, const YAML::Node& resolved_config);
// Restores what save_checkpoint wrote from <dir>/checkpoint.pt. Missing or unreadable: nb::Error with the path.
TrainState load_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam* optimiser);
std::string checkpoint_path(const std::string& dir);

}  // namespace nb
