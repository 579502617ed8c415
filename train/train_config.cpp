#include "train/train_config.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>
#include <type_traits>
#include <utility>

#include "nb/config/config_reader.h"

namespace nb {
namespace {

// One list of settings, walked by the reader, the writers and the settings reference, so they cannot drift
// apart: key ("section.key" or "key" at the top level), the field, its help and, for numbers, the range every
// value (every element of a list) must lie in, which read_train_config checks.
template <typename Visit>
void visit_settings(TrainConfig& c, Visit&& v) {
  v("data.root", c.data.root, "dataset root: sequences/ and poses/ in the KITTI layout (required)");
  v("data.train_sequences", c.train_sequences, "sequences trained on (at least one)");
  v("data.val_sequences", c.val_sequences, "held-out sequences validated during and after training");
  v("data.select_sequences", c.select_sequences,
    "validation split that chooses the kept checkpoint OUT/best/ (empty: the last checkpoint is the result)");
  v("data.width", c.data.width, "network input width in pixels (a multiple of 32)", 32, 4096);
  v("data.height", c.data.height, "network input height in pixels (a multiple of 32)", 32, 4096);
  v("data.window", c.data.window, "frames per window N (the paper: 3)", 2, 10);
  v("data.left_camera", c.data.left_camera, "camera of the monocular frames (its image_N folder)", 0, 3);
  v("data.right_camera", c.data.right_camera, "camera folder of the stereo term's right frames", 0, 3);
  v("data.strides", c.data.strides, "frame strides: each window listed once per stride ({1}: the paper)", 1, 100);
  v("data.val_max_frames", c.val_max_frames, "frames validated per sequence (0: all)", 0, 1 << 30);
  v("data.depth_eval_frames", c.depth_eval_frames, "frames per validation sequence scored against depth_2/ (0: off)", 0,
    1 << 30);
  v("model.encoder_depth", c.depth.encoder_depth, "depth net's ResNet encoder: 18, 34 or 50 (the paper: 50)");
  v("model.scales", c.depth.scales, "disparity outputs at 1, 1/2, 1/4, 1/8 of the input", 1, 4);
  v("model.min_depth", c.depth.min_depth, "depth of disparity 1 in metres (0 < min < max)");
  v("model.max_depth", c.depth.max_depth, "depth of disparity 0 in metres");
  v("model.initial_depth", c.depth.initial_depth, "depth the untrained net predicts (the disparity convs' bias)");
  v("model.pose_widths", c.pose.widths, "channels of the pose net's 7 stride-2 convolutions");
  v("model.pose_rotation_scale", c.pose.rotation_scale,
    "pose net output scale of the rotations (small initial motions)");
  v("model.pose_translation_scale", c.pose.translation_scale, "pose net output scale of the translations");
  v("model.pose_mirror_symmetric", c.pose.mirror_symmetric,
    "motion = mean of the window's prediction and the mirrored window's, mirrored back");
  v("loss.ssim_weight", c.loss.ssim_weight, "a in (1 - a) L1 + a (1 - SSIM) / 2", 0.0, 1.0);
  v("loss.temporal", c.loss.temporal, "weight of the photometric term over every window edge (0: off)", 0.0, 1e6);
  v("loss.stereo", c.loss.stereo, "weight of the first frame's left-right photometric term (metric scale)", 0.0, 1e6);
  v("loss.cycle", c.loss.cycle, "weight of the pose cycle consistency (the paper states no weight)", 0.0, 1e6);
  v("loss.cycle_scale_free", c.loss.cycle_scale_free,
    "the cycle's translation error relative to its motions' mean length (neutral to their scale); false: the paper's");
  v("loss.smoothness", c.loss.smoothness, "weight of the edge-aware disparity smoothness (not in the paper)", 0.0, 1e6);
  v("loss.min_reprojection", c.loss.min_reprojection, "per pixel the minimum over a target's sources (Monodepth2)");
  v("loss.automask", c.loss.automask, "per pixel the smaller of the warped and unwarped source's error (Monodepth2)");
  v("loss.full_resolution", c.loss.full_resolution,
    "photometric terms at the input size (Monodepth2); false: at each disparity's size");
  v("loss.coarse_to_fine", c.coarse_to_fine, "temporal term downsampled 2^level times per stage (with _ends)", 0, 5);
  v("loss.coarse_to_fine_ends", c.coarse_to_fine_ends, "fraction of all steps at which each stage ends (increasing)",
    0.0, 1.0);
  v("loss.temporal_starts", c.temporal_starts, "fraction of the steps before the temporal and cycle terms start", 0.0,
    0.99);
  v("loss.distill", c.distill, "weight of the pose net's pull toward its refined edges (self-distillation; 0: off)",
    0.0, 1000.0);
  v("refine.method", c.refine.method,
    "test-time pose refinement: direct (Levenberg-Marquardt) or adam (the reference)");
  using Limits = RefinementLimits;
  v("refine.levels", c.refine.levels, "pyramid levels refined at, in order (empty: no refinement)", 0,
    Limits::max_level);
  v("refine.iterations", c.refine.iterations, "steps per level (direct: at most)", 0, Limits::max_iterations);
  v("refine.brightness", c.refine.brightness, "direct: an affine brightness per frame pair (exposure changes)");
  v("refine.translation_step", c.refine.translation_step, "adam: first step of each translation coordinate (m)",
    Limits::min_step, Limits::max_translation_step);
  v("refine.rotation_step", c.refine.rotation_step, "adam: first step of each rotation coordinate (rad)",
    Limits::min_step, Limits::max_rotation_step);
  v("loader.batch_size", c.loader.batch_size, "windows per step (per rank)", 1, 1024);
  v("loader.workers", c.loader.workers, "loader threads", 1, 64);
  v("loader.prefetch", c.loader.prefetch, "batches made ahead of the training step");
  v("loader.augment", c.loader.augment, "colour jitter of the nets' inputs (the losses see the original images)");
  v("loader.flip", c.loader.flip, "mirror half of the windows, for the nets and the losses");
  v("loader.brightness", c.loader.jitter.brightness, "colour jitter: largest relative brightness change");
  v("loader.contrast", c.loader.jitter.contrast, "colour jitter: largest relative contrast change");
  v("loader.saturation", c.loader.jitter.saturation, "colour jitter: largest relative saturation change");
  v("loader.hue", c.loader.jitter.hue, "colour jitter: largest hue change (turns)");
  v("optim.lr", c.lr, "Adam's learning rate (the paper: 1e-4)", 1e-9, 1.0);
  v("optim.pose_lr_scale", c.pose_lr_scale, "the pose net's learning rate relative to optim.lr", 1e-3, 1e3);
  v("optim.beta1", c.beta1, "Adam's beta1", 0.0, 1.0 - 1e-9);
  v("optim.beta2", c.beta2, "Adam's beta2", 0.0, 1.0 - 1e-9);
  v("optim.lr_halve_every", c.lr_halve_every, "fraction of all steps after which the learning rate halves", 1e-3, 1.0);
  v("optim.ema_decay", c.ema_decay, "> 0: validate, keep and export the weights' moving average with this decay", 0.0,
    0.9999);
  v("optim.epochs", c.epochs, "passes over the training windows", 1, 100000);
  v("optim.max_steps", c.max_steps, "steps in all (0: epochs x batches per epoch)", 0LL, 1LL << 50);
  v("device", c.device, "auto (cuda where available), cpu or cuda");
  v("threads", c.threads, "torch threads (0: nb_train --threads)", 0, 1024);
  v("seed", c.seed, "seed of the nets' initialisation and the loader's order");
  v("out_dir", c.out_dir, "output folder: checkpoint.pt, config.yaml, log.jsonl, best/");
  v("checkpoint_every", c.checkpoint_every, "steps between checkpoints", 1, 1 << 30);
  v("log_every", c.log_every, "steps between log.jsonl lines", 1, 1 << 30);
  v("validate_every", c.validate_every, "steps between validations (0: once per epoch)", 0, 1 << 30);
  v("max_minutes", c.max_minutes, "wall-clock budget; a checkpoint, then stop (0: none)", 0.0, 1e9);
}

template <typename T>
struct is_list : std::false_type {};
template <typename T>
struct is_list<std::vector<T>> : std::true_type {};

// Every value of a setting (each element of a list) in [lo, hi], as check_range words it.
template <typename T, typename Lo, typename Hi>
void check_setting(const ConfigReader& top, const std::string& path, const T& value, Lo lo, Hi hi) {
  if constexpr (is_list<T>::value) {
    for (const auto& x : value) check_setting(top, path, x, lo, hi);
  } else {
    check_range(top, path, value, static_cast<T>(lo), static_cast<T>(hi));
  }
}

template <typename T>
std::string type_name() {
  if constexpr (is_list<T>::value)
    return "list of " + type_name<typename T::value_type>() + "s";
  else if constexpr (std::is_same_v<T, bool>)
    return "bool";
  else if constexpr (std::is_integral_v<T>)
    return "integer";
  else if constexpr (std::is_floating_point_v<T>)
    return "number";
  else
    return "string";
}

std::pair<std::string, std::string> split_key(const std::string& path) {
  const auto dot = path.find('.');
  if (dot == std::string::npos) return {"", path};
  return {path.substr(0, dot), path.substr(dot + 1)};
}

}  // namespace

TrainConfig read_train_config(const YAML::Node& root, const std::string& file) {
  TrainConfig c;
  ConfigReader top(root, file);
  std::map<std::string, ConfigReader> sections;
  const auto section_reader = [&](const std::string& section) -> ConfigReader& {
    auto it = sections.find(section);
    if (it == sections.end()) it = sections.emplace(section, top.child(section)).first;
    return it->second;
  };
  visit_settings(c, [&](const std::string& path, auto& value, const char*, auto... range) {
    const auto [section, key] = split_key(path);
    if (section.empty())
      top.get(key, value);
    else
      section_reader(section).get(key, value);
    if constexpr (sizeof...(range) == 2) check_setting(top, path, value, range...);
  });
  // Settings that were removed: measured worse and off in every preset. Configs and checkpoints that still
  // carry them at false (their default then) read as before; true is refused, naming the key.
  for (const auto& [section, key, what] :
       {std::tuple{"data", "reverse", "every window also reversed in time"},
        std::tuple{"model", "pose_coordinates", "the pose net's pixel-coordinate input channels"}}) {
    ConfigReader& reader = section_reader(section);
    bool on = false;
    reader.get(key, on);
    if (on)
      reader.error(std::string("'") + section + "." + key + "' (" + what +
                   ") was removed: it measured worse (docs/results/training.md); delete the key");
  }
  for (const auto& [name, reader] : sections) reader.finish();
  top.finish();

  if (c.data.root.empty()) top.error("missing required key 'data.root'");
  if (c.train_sequences.empty()) top.error("'data.train_sequences' must list at least one sequence");
  if (c.data.strides.empty()) top.error("'data.strides' must list at least one stride");
  if (c.data.width % 32 || c.data.height % 32) top.error("'data.width' and 'data.height' must be multiples of 32");
  if (c.depth.encoder_depth != 18 && c.depth.encoder_depth != 34 && c.depth.encoder_depth != 50)
    top.error("'model.encoder_depth' must be 18, 34 or 50");
  if (!(c.depth.min_depth > 0 && c.depth.max_depth > c.depth.min_depth))
    top.error("'model.min_depth' and 'model.max_depth' must satisfy 0 < min < max");
  if (c.pose.widths.size() != 7) top.error("'model.pose_widths' must list 7 widths");
  if (c.coarse_to_fine.size() != c.coarse_to_fine_ends.size())
    top.error("'loss.coarse_to_fine' and 'loss.coarse_to_fine_ends' must have the same length");
  for (size_t k = 1; k < c.coarse_to_fine_ends.size(); ++k)
    if (c.coarse_to_fine_ends[k] <= c.coarse_to_fine_ends[k - 1]) top.error("'loss.coarse_to_fine_ends' must increase");
  if (c.distill > 0 && c.refine.levels.empty())
    top.error("'loss.distill' > 0 needs the refinement that makes its targets: set 'refine.levels'");
  if (c.refine.method != "direct" && c.refine.method != "adam")
    top.error("'refine.method' = '" + c.refine.method + "' (must be direct or adam)");
  for (size_t k = 0; k < c.select_sequences.size(); ++k) {
    const std::string& s = c.select_sequences[k];
    const auto listed = [&](const std::vector<std::string>& v) { return std::find(v.begin(), v.end(), s) != v.end(); };
    if (std::find(c.select_sequences.begin(), c.select_sequences.begin() + k, s) != c.select_sequences.begin() + k)
      top.error("'data.select_sequences' lists '" + s + "' twice");
    // The selection split is validated anyway; a held-out route in it would choose the nets it scores.
    if (listed(c.val_sequences))
      top.error("'data.select_sequences' and 'data.val_sequences' both list '" + s +
                "': a selection route must not be a held-out one");
    if (listed(c.train_sequences))
      top.error("'data.select_sequences' and 'data.train_sequences' both list '" + s +
                "': a selection route must not be trained on");
  }
  c.pose.window = c.data.window;
  c.loss.min_depth = c.depth.min_depth;
  c.loss.max_depth = c.depth.max_depth;
  c.loader.seed = c.seed;
  return c;
}

YAML::Node train_config_to_yaml(const TrainConfig& config) {
  TrainConfig c = config;
  YAML::Node root;
  visit_settings(c, [&](const std::string& path, auto& value, const char*, auto...) {
    const auto [section, key] = split_key(path);
    if (section.empty())
      root[key] = value;
    else
      root[section][key] = value;
  });
  return root;
}

nlohmann::json train_config_to_json(const TrainConfig& config) {
  TrainConfig c = config;
  nlohmann::json root = nlohmann::json::object();
  visit_settings(c, [&](const std::string& path, auto& value, const char*, auto...) {
    const auto [section, key] = split_key(path);
    if (section.empty())
      root[key] = value;
    else
      root[section][key] = value;
  });
  return root;
}

std::vector<SettingDoc> settings_reference() {
  TrainConfig c;
  std::vector<SettingDoc> out;
  visit_settings(c, [&](const std::string& path, auto& value, const char* help, auto... range) {
    using T = std::decay_t<decltype(value)>;
    SettingDoc d{path, type_name<T>(), nlohmann::json(value).dump(), "", help};
    if constexpr (sizeof...(range) == 2) {
      const double bounds[] = {static_cast<double>(range)...};
      char text[64];
      std::snprintf(text, sizeof(text), "%s%.12g to %.12g", is_list<T>::value ? "each " : "", bounds[0], bounds[1]);
      d.range = text;
    }
    out.push_back(d);
  });
  return out;
}

std::string settings_markdown() {
  std::string md =
      "# nb_train's settings\n\n"
      "Generated by `nb_train --help-settings` from the one list the config reader uses (`visit_settings` in\n"
      "`train/train_config.cpp`); a test keeps this file equal to it. Unknown keys are errors; `base:` names a\n"
      "config whose keys this one overrides; `--set KEY=VALUE` overrides both.\n\n"
      "| key | type | default | range | meaning |\n|---|---|---|---|---|\n";
  for (const SettingDoc& d : settings_reference())
    md += "| `" + d.key + "` | " + d.type + " | `" + d.default_value + "` | " + d.range + " | " + d.help + " |\n";
  return md;
}

}  // namespace nb
