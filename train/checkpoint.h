// Training checkpoints: depth net, pose net, Adam state, step, torch RNG state and the resolved config in
// one archive, written atomically; config.yaml beside it is a readable copy, the archive is authoritative.
#pragma once
#include <yaml-cpp/yaml.h>

#include <limits>
#include <string>
#include <vector>

#include <torch/optim/adam.h>

#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "train/weight_average.h"

namespace nb {

struct TrainState {
  long long step = 0;  // optimiser steps done
  // The kept checkpoint (best/, train/checkpoint_selection.h) only: the mean t_err that chose it and over
  // which sequences ("05,06"); NaN and empty in the run's own checkpoint.
  double selection_t_err_pct = std::numeric_limits<double>::quiet_NaN();
  std::string selection_sequences{};
};

// The parameter groups of the optimiser whose state a checkpoint holds: group 0 the depth net's
// parameters, group 1 the pose net's (their own lr: optim.pose_lr_scale).
std::vector<torch::optim::OptimizerParamGroup> optimiser_groups(DepthNet& depth, PoseNet& pose);

// Writes <dir>/checkpoint.pt, then its copy <dir>/config.yaml (both atomically). A write error (full
// disk) or a non-finite parameter is an nb::Error naming the path; the previous checkpoint then stays.
// With `average` (optim.ema_decay) the averaged nets are the archive's nets (what validation, nb_export
// and nb_infer use) and the trained ones are stored beside them for a resume.
void save_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam& optimiser,
                     const TrainState& state, const YAML::Node& resolved_config, WeightAverage* average = nullptr);
// Restores a run from <dir>/checkpoint.pt to resume it: the trained nets, Adam, step and RNG; `average`,
// when given, gets the averaged nets (the trained ones where the run kept no average). Missing or
// unreadable: nb::Error with the path.
TrainState load_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam& optimiser,
                           WeightAverage* average = nullptr);
// The nets a checkpoint is scored and exported by: the weight average where the run kept one, else the
// trained nets; with the step and selection record.
TrainState load_checkpoint_nets(const std::string& dir, DepthNet& depth, PoseNet& pose);
// The step and selection record of <dir>/checkpoint.pt, without loading the nets.
TrainState read_checkpoint_state(const std::string& dir);
// The resolved config stored in <dir>/checkpoint.pt (config.yaml for archives older than that).
YAML::Node read_checkpoint_config(const std::string& dir);
// Before a resume writes anything: refuses (nb::Error naming the keys) a config whose networks differ
// from the checkpoint's; then, with repair_config_yaml (the rank that saves), rewrites config.yaml from
// the checkpoint if a kill between the two renames left it stale.
void check_resume(const std::string& dir, const YAML::Node& resolved_config, bool repair_config_yaml);
std::string checkpoint_path(const std::string& dir);

}  // namespace nb
