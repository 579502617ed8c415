#include "train/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

#include "nb/base/error.h"
#include "nb/config/config_reader.h"
#include "nb/io/atomic_file.h"
#include "nb/io/sink_file.h"

namespace nb {
namespace {
namespace fs = std::filesystem;

std::string config_yaml_path(const std::string& dir) { return (fs::path(dir) / "config.yaml").string(); }

std::string config_file_text(long long step, const std::string& config) {
  return "# resolved nb_train config of the checkpoint beside it (step " + std::to_string(step) +
         "; a copy of the one stored in checkpoint.pt)\n" + config + "\n";
}

// A NaN/Inf weight would make the checkpoint useless; refusing to save keeps the previous one.
void require_finite(torch::nn::Module& net, const char* which, const std::string& path, long long step) {
  const auto check = [&](const std::string& name, const torch::Tensor& t) {
    if (!torch::isfinite(t).all().item<bool>())
      fail("not saving ", path, " at step ", step, ": ", which, " tensor ", name,
           " is not finite; the previous checkpoint stays (try a lower optim.lr)");
  };
  for (const auto& p : net.named_parameters()) check(p.key(), p.value());
  for (const auto& b : net.named_buffers()) check(b.key(), b.value());
}

// torch's own file writer aborts the process on a full disk; write_through_sink reports it instead.
void save_archive(torch::serialize::OutputArchive& archive, const std::string& tmp, const std::string& path) {
  try {
    write_through_sink(tmp, "checkpoint " + path, [&](const ByteSink& sink) { archive.save_to(sink); });
  } catch (const c10::Error& e) {
    fail("cannot write checkpoint ", path, ": ", e.what_without_backtrace());
  }
}

// What an archive holds besides the nets (config: none in archives older than the stored config).
struct StoredState {
  TrainState state;
  std::optional<std::string> config;
};

torch::serialize::InputArchive open_archive(const std::string& path) {
  if (!fs::exists(path)) fail("checkpoint not found: ", path);
  torch::serialize::InputArchive root;
  try {
    root.load_from(path);
  } catch (const c10::Error& e) {
    fail("cannot load checkpoint ", path, ": ", e.what_without_backtrace());
  }
  return root;
}

StoredState read_stored_state(torch::serialize::InputArchive& root, const std::string& path) {
  StoredState s;
  try {
    torch::Tensor step, score;
    root.read("step", step);
    s.state.step = step.item<int64_t>();
    c10::IValue config, sequences;
    if (root.try_read("config", config)) s.config = config.toStringRef();
    if (root.try_read("selection_t_err_pct", score)) s.state.selection_t_err_pct = score.item<double>();
    if (root.try_read("selection_sequences", sequences)) s.state.selection_sequences = sequences.toStringRef();
  } catch (const c10::Error& e) {
    fail("cannot load checkpoint ", path, ": ", e.what_without_backtrace());
  }
  return s;
}

StoredState read_stored_state(const std::string& dir) {
  const std::string path = checkpoint_path(dir);
  torch::serialize::InputArchive root = open_archive(path);
  return read_stored_state(root, path);
}

YAML::Node stored_config(const std::string& dir, const StoredState& s) {
  if (!s.config) return load_yaml_file(config_yaml_path(dir));
  try {
    return YAML::Load(*s.config);
  } catch (const YAML::Exception& e) {
    fail(checkpoint_path(dir), ": stored config: ", e.msg);
  }
}

// The value of "section.key" in flow style, "(missing)" when absent.
std::string setting(const YAML::Node& root, const std::string& key) {
  const auto dot = key.find('.');
  const YAML::Node section = root[key.substr(0, dot)];
  if (!section.IsMap()) return "(missing)";
  const YAML::Node value = section[key.substr(dot + 1)];
  if (!value.IsDefined()) return "(missing)";
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  out << value;
  return out.c_str();
}

// The settings that define the nets and what their outputs mean: the window and input size and every
// model key, except model.initial_depth (it only sets the untrained net's bias).
std::vector<std::string> network_keys(const YAML::Node& a, const YAML::Node& b) {
  std::vector<std::string> keys = {"data.window", "data.width", "data.height"};
  for (const YAML::Node& root : {a, b}) {
    if (!root["model"].IsMap()) continue;
    for (const auto& kv : root["model"]) {
      const std::string key = "model." + kv.first.as<std::string>();
      if (key != "model.initial_depth" && std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    }
  }
  return keys;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::string checkpoint_path(const std::string& dir) { return (fs::path(dir) / "checkpoint.pt").string(); }

namespace {

// Checkpoints written before optim.pose_lr_scale hold one Adam group over the same parameters in the same
// order (depth net, then pose net): their per-parameter state is moved onto the two groups.
void load_optimiser(torch::optim::Adam& adam, torch::serialize::InputArchive& archive) {
  try {
    adam.load(archive);
    return;
  } catch (const c10::Error&) {
    if (adam.param_groups().size() == 1) throw;
  }
  std::vector<torch::Tensor> params;
  for (auto& group : adam.param_groups())
    for (const auto& p : group.params()) params.push_back(p);
  torch::optim::Adam single(params, static_cast<const torch::optim::AdamOptions&>(adam.defaults()));
  single.load(archive);
  for (auto& [key, state] : single.state()) adam.state()[key] = std::move(state);
}

}  // namespace

std::vector<torch::optim::OptimizerParamGroup> optimiser_groups(DepthNet& depth, PoseNet& pose) {
  return {torch::optim::OptimizerParamGroup(depth->parameters()),
          torch::optim::OptimizerParamGroup(pose->parameters())};
}

void save_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam& optimiser,
                     const TrainState& state, const YAML::Node& resolved_config, WeightAverage* average) {
  const std::string path = checkpoint_path(dir);
  const std::string config = YAML::Dump(resolved_config);
  torch::serialize::OutputArchive root, optim_ar;
  const auto write_nets = [&](DepthNet& d, PoseNet& p, const std::string& key, const std::string& what) {
    require_finite(*d, (what + "depth net").c_str(), path, state.step);
    require_finite(*p, (what + "pose net").c_str(), path, state.step);
    torch::serialize::OutputArchive depth_ar, pose_ar;
    d->save(depth_ar);
    p->save(pose_ar);
    root.write(key + "depth_net", depth_ar);
    root.write(key + "pose_net", pose_ar);
  };
  if (average) {
    write_nets(average->depth, average->pose, "", "averaged ");
    write_nets(depth, pose, "trained_", "trained ");
  } else {
    write_nets(depth, pose, "", "");
  }
  optimiser.save(optim_ar);
  root.write("optimiser", optim_ar);
  root.write("step", torch::tensor(static_cast<int64_t>(state.step)));
  root.write("rng", at::detail::getDefaultCPUGenerator().get_state());
  // The config travels inside the archive: one rename switches nets, step and config together.
  root.write("config", c10::IValue(config));
  if (!state.selection_sequences.empty()) {
    root.write("selection_t_err_pct", torch::tensor(state.selection_t_err_pct, torch::kFloat64));
    root.write("selection_sequences", c10::IValue(state.selection_sequences));
  }
  write_path_atomic(path, [&](const std::string& tmp) { save_archive(root, tmp, path); });
  write_file_atomic(config_yaml_path(dir), [&](std::ostream& os) { os << config_file_text(state.step, config); });
}

namespace {

// Loads the nets stored under `prefix` + "depth_net" / "pose_net"; false where the archive has none.
bool read_nets(torch::serialize::InputArchive& root, const std::string& prefix, DepthNet& depth, PoseNet& pose) {
  torch::serialize::InputArchive depth_ar, pose_ar;
  if (!root.try_read(prefix + "depth_net", depth_ar)) return false;
  root.read(prefix + "pose_net", pose_ar);
  depth->load(depth_ar);
  pose->load(pose_ar);
  return true;
}

// The nets scored and exported ("depth_net", "pose_net": the average where the run kept one).
void read_scored_nets(torch::serialize::InputArchive& root, DepthNet& depth, PoseNet& pose) {
  if (read_nets(root, "", depth, pose)) return;
  torch::serialize::InputArchive missing;
  root.read("depth_net", missing);  // throws c10::Error naming the key
}

template <typename Load>
void load_or_fail(const std::string& path, Load&& load) {
  try {
    load();
  } catch (const c10::Error& e) {
    fail("cannot load checkpoint ", path, " (does it match this config's networks?): ", e.what_without_backtrace());
  }
}

}  // namespace

TrainState load_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam& optimiser,
                           WeightAverage* average) {
  const std::string path = checkpoint_path(dir);
  torch::serialize::InputArchive root = open_archive(path);
  TrainState state;
  load_or_fail(path, [&] {
    if (!read_nets(root, "trained_", depth, pose)) read_scored_nets(root, depth, pose);
    if (average) read_scored_nets(root, average->depth, average->pose);
    torch::serialize::InputArchive optim_ar;
    root.read("optimiser", optim_ar);
    load_optimiser(optimiser, optim_ar);
    torch::Tensor step, rng;
    root.read("step", step);
    root.read("rng", rng);
    at::Generator generator = at::detail::getDefaultCPUGenerator();
    generator.set_state(rng);
    state.step = step.item<int64_t>();
  });
  return state;
}

TrainState load_checkpoint_nets(const std::string& dir, DepthNet& depth, PoseNet& pose) {
  const std::string path = checkpoint_path(dir);
  torch::serialize::InputArchive root = open_archive(path);
  load_or_fail(path, [&] { read_scored_nets(root, depth, pose); });
  return read_stored_state(root, path).state;
}

TrainState read_checkpoint_state(const std::string& dir) { return read_stored_state(dir).state; }

YAML::Node read_checkpoint_config(const std::string& dir) { return stored_config(dir, read_stored_state(dir)); }

void check_resume(const std::string& dir, const YAML::Node& resolved_config, bool repair_config_yaml) {
  const StoredState s = read_stored_state(dir);
  const YAML::Node saved = stored_config(dir, s);
  std::string changed;
  for (const auto& key : network_keys(resolved_config, saved)) {
    const std::string now = setting(resolved_config, key), then = setting(saved, key);
    if (now != then) changed += (changed.empty() ? "" : ", ") + key + " " + now + " (checkpoint: " + then + ")";
  }
  if (!changed.empty())
    fail("cannot resume from ", checkpoint_path(dir), ": this run's networks differ from the checkpoint's: ", changed,
         "; nothing was written (keep the saved values or use a new out_dir)");
  if (!s.config || !repair_config_yaml) return;
  const std::string text = config_file_text(s.state.step, *s.config);
  if (read_text(config_yaml_path(dir)) != text)
    write_file_atomic(config_yaml_path(dir), [&](std::ostream& os) { os << text; });
}

}  // namespace nb
