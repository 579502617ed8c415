// Settings of nb_train, read from YAML (nb/config/config_reader.h: unknown keys are errors) and written
// back in full as the resolved config saved beside every checkpoint.
#pragma once
#include <yaml-cpp/yaml.h>
#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/refine/pose_refinement.h"
#include "nb/torch/window_loader.h"

namespace nb {

struct TrainConfig {
  WindowDatasetOptions data;  // data.root, width, height, window, cameras
  std::vector<std::string> train_sequences, val_sequences;
  // A validation split that chooses the kept checkpoint <out_dir>/best/ (train/checkpoint_selection.h):
  // validated with val_sequences; empty: no selection, the last checkpoint is the result.
  std::vector<std::string> select_sequences;
  int val_max_frames = 0;      // 0 = whole val sequences
  int depth_eval_frames = 20;  // frames per val sequence scored against depth_2/ (0 = off)
  DepthNetOptions depth;
  PoseNetOptions pose;
  WindowLossOptions loss;
  PoseRefinementOptions refine;  // test-time pose refinement of the validated (and exported) odometry
  LoaderOptions loader;
  double lr = 1e-4, beta1 = 0.9, beta2 = 0.999;
  // Coarse-to-fine temporal term: on images downsampled 2^coarse_to_fine[k] times until the fraction
  // coarse_to_fine_ends[k] of all iterations, then at the input size (see WindowLossOptions::temporal_level).
  std::vector<int> coarse_to_fine;
  std::vector<double> coarse_to_fine_ends;
  // The temporal and cycle terms (and so the pose net) start at this fraction of the iterations; before
  // it the depth net learns from the stereo term alone (0: from the start, the paper).
  double temporal_starts = 0;
  // > 0: self-distillation (nb/losses/pose_distillation.h) with this weight: the pose net's edges also pulled
  // toward themselves refined by direct alignment (refine.levels, iterations, brightness) under the depth
  // net's depth, from the temporal term's start on.
  double distill = 0;
  double pose_lr_scale = 1;     // the pose net's lr relative to optim.lr (the paper: 1, one lr for both)
  double lr_halve_every = 0.2;  // fraction of all iterations after which lr is halved (the paper: 1/5)
  // > 0: the nets validated, kept and exported are the exponential moving average of the weights with
  // this decay per step (train/weight_average.h); 0: the last step's (the paper).
  double ema_decay = 0;
  int epochs = 30;
  long long max_steps = 0;  // 0 = epochs x batches per epoch
  std::string device = "auto";
  int threads = 0;  // torch threads; 0 = nb_train --threads
  unsigned long long seed = 1;
  std::string out_dir = "runs/train";
  int checkpoint_every = 500, log_every = 10;
  int validate_every = 0;  // steps between validations; 0 = once per epoch
  double max_minutes = 0;  // wall-clock budget; 0 = none
};

// Reads `root` (already merged with --set overrides). `file` names the source in errors.
TrainConfig read_train_config(const YAML::Node& root, const std::string& file);
// Every setting, defaults included, in the same layout read_train_config reads.
YAML::Node train_config_to_yaml(const TrainConfig& config);
// The same as JSON, each value with its C++ type (sequence names "00" stay strings): an export's metadata.
nlohmann::json train_config_to_json(const TrainConfig& config);

// One setting as the settings reference states it.
struct SettingDoc {
  std::string key, type, default_value, range, help;  // default: JSON; range: "" where any value of the type is read
};
// Every setting of TrainConfig, in the config's order.
std::vector<SettingDoc> settings_reference();
// The reference as docs/settings.md holds it (nb_train --help-settings prints it).
std::string settings_markdown();

}  // namespace nb
