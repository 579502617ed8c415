#include "train/trainer.h"

#include <torch/optim/adam.h>
#include <torch/utils.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"
#include "nb/io/json_writer.h"
#include "nb/io/pose_io.h"
#include "nb/torch/runtime.h"
#include "train/checkpoint.h"
#include "nb/app/progress_bar.h"
#include "train/validation.h"

namespace nb {
namespace {

std::atomic<int> g_stop_signal{0};
extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

// SIGINT (Ctrl-C) and SIGTERM (schedulers, kill) ask the loop to stop after the current step and save;
// the previous handlers come back on every exit path.
class StopSignals {
 public:
  StopSignals() : int_(std::signal(SIGINT, on_stop_signal)), term_(std::signal(SIGTERM, on_stop_signal)) { g_stop_signal = 0; }
  ~StopSignals() {
    std::signal(SIGINT, int_);
    std::signal(SIGTERM, term_);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  static int received() { return g_stop_signal; }

 private:
  void (*int_)(int);
  void (*term_)(int);
};

int64_t parameter_count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// Resident and peak resident memory of this process in MiB (/proc/self/status VmRSS, VmHWM).
std::pair<double, double> process_memory_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  double rss = 0, peak = 0;
  while (std::getline(in, line)) {
    std::istringstream is(line.substr(line.find(':') + 1));
    if (line.rfind("VmRSS:", 0) == 0) is >> rss;
    if (line.rfind("VmHWM:", 0) == 0) is >> peak;
  }
  return {rss / 1024.0, peak / 1024.0};
}

void log_validation(JsonWriter& json, long long step, size_t epoch, const SequenceValidation& v) {
  json.begin_object()
      .field("type", "val")
      .field("step", step)
      .field("epoch", epoch)
      .field("sequence", v.sequence)
      .field("frames", v.raw.frames)
      .field("t_err_pct", v.raw.t_err_pct)
      .field("r_err_deg_per_100m", v.raw.r_err_deg_per_100m)
      .field("ate_m", v.raw.ate_m)
      .field("t_err_7dof_pct", v.sim3.t_err_pct)
      .field("r_err_7dof_deg_per_100m", v.sim3.r_err_deg_per_100m)
      .field("ate_7dof_m", v.sim3.ate_m)
      .field("scale_7dof", v.sim3.scale)
      .field("zero_motion_t_err_pct", v.zero_motion.t_err_pct)
      .field("constant_velocity_t_err_pct", v.constant_velocity.t_err_pct)
      .field("zero_motion_ate_m", v.zero_motion.ate_m)
      .field("constant_velocity_ate_m", v.constant_velocity.ate_m)
      .field("depth_frames", v.depth.frames)
      .field("depth_abs_rel", v.depth.abs_rel)
      .field("depth_rmse_m", v.depth.rmse)
      .field("depth_a1", v.depth.a1)
      .field("depth_median_ratio", v.depth.median_ratio)
      .end_object();
}

void print_validation(const SequenceValidation& v) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "val %s (%zu frames): t_err %.2f%% r_err %.2f deg/100m ATE %.2f m | 7-DoF: t_err %.2f%% ATE %.2f m "
                "scale %.3f | zero-motion t_err %.2f%%, const-velocity t_err %.2f%%",
                v.sequence.c_str(), v.raw.frames, v.raw.t_err_pct, v.raw.r_err_deg_per_100m, v.raw.ate_m,
                v.sim3.t_err_pct, v.sim3.ate_m, v.sim3.scale, v.zero_motion.t_err_pct, v.constant_velocity.t_err_pct);
  std::cerr << buf << '\n';
  if (v.depth.frames > 0) {
    std::snprintf(buf, sizeof buf, "val %s depth (%zu frames): abs_rel %.3f rmse %.2f m a1 %.3f median gt/pred %.3f",
                  v.sequence.c_str(), v.depth.frames, v.depth.abs_rel, v.depth.rmse, v.depth.a1, v.depth.median_ratio);
    std::cerr << buf << '\n';
  }
}

ValidationInput validation_input(const TrainConfig& c, const c10::Device& device) {
  ValidationInput in;
  in.width = c.data.width;
  in.height = c.data.height;
  in.window = c.data.window;
  in.left_camera = c.data.left_camera;
  in.max_frames = c.val_max_frames;
  in.depth_frames = c.depth_eval_frames;
  in.device = device;
  return in;
}

}  // namespace

std::vector<SequenceValidation> validate_checkpoint(const TrainConfig& c) {
  const c10::Device device = select_device(c.device);
  DepthNet depth(c.depth);
  PoseNet pose(c.pose);
  load_checkpoint(c.out_dir, depth, pose, nullptr);
  depth->to(device);
  pose->to(device);
  std::vector<SequenceValidation> out;
  for (const auto& name : c.val_sequences) {
    out.push_back(validate_sequence(depth, pose, KittiSequence(c.data.root, name), validation_input(c, device)));
    print_validation(out.back());
    write_kitti_poses((std::filesystem::path(c.out_dir) / ("val_" + name + ".txt")).string(), out.back().trajectory);
  }
  return out;
}

double scheduled_lr(const TrainConfig& c, long long step, long long total) {
  const double period = std::max(1.0, c.lr_halve_every * static_cast<double>(total));
  return c.lr * std::pow(0.5, std::floor(static_cast<double>(step) / period));
}

int scheduled_temporal_level(const TrainConfig& c, long long step, long long total) {
  for (size_t k = 0; k < c.coarse_to_fine.size(); ++k)
    if (static_cast<double>(step) < c.coarse_to_fine_ends[k] * static_cast<double>(total)) return c.coarse_to_fine[k];
  return 0;
}

namespace {

// The nets and their optimiser, on the device, restored from the checkpoint when resuming.
struct Model {
  DepthNet depth;
  PoseNet pose;
  torch::optim::Adam optimiser;
  TrainState state;

  Model(const TrainConfig& c, const c10::Device& device, bool resume)
      : depth(c.depth), pose(c.pose), optimiser(parameters(depth, pose, device), torch::optim::AdamOptions(c.lr).betas({c.beta1, c.beta2})) {
    if (resume) state = load_checkpoint(c.out_dir, depth, pose, &optimiser);
  }
  static std::vector<torch::Tensor> parameters(DepthNet& depth, PoseNet& pose, const c10::Device& device) {
    depth->to(device);
    pose->to(device);
    std::vector<torch::Tensor> params = depth->parameters();
    for (const auto& p : pose->parameters()) params.push_back(p);
    return params;
  }
};

struct StepResult {
  std::map<std::string, double> terms;  // the loss terms and the total under "loss"
  double lr = 0;
};

// One optimiser step on `batch` at the scheduled lr and pyramid level. A non-finite loss stops training
// before the update (the last checkpoint stays).
StepResult train_step(const TrainConfig& c, Model& m, const TrainBatch& batch,
                                         const c10::Device& device, long long total) {
  const double lr = scheduled_lr(c, m.state.step, total);
  for (auto& group : m.optimiser.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  WindowBatch data = batch.data;
  data.frames = data.frames.to(device);
  data.right = data.right.to(device);
  data.K = data.K.to(device);
  data.K_inv = data.K_inv.to(device);
  data.T_right_left = data.T_right_left.to(device);
  const auto input = batch.input.to(device);
  const int64_t B = input.size(0), N = input.size(1), H = input.size(3), W = input.size(4);

  const auto disps = m.depth->forward(input.view({B * N, 3, H, W}));
  const auto poses = m.pose->forward(input.view({B, N * 3, H, W}));
  WindowLossOptions loss_options = c.loss;
  loss_options.temporal_level = scheduled_temporal_level(c, m.state.step, total);
  WindowLoss loss = window_loss(data, disps, poses, loss_options);
  const double total_loss = loss.total.item<double>();
  if (!std::isfinite(total_loss)) {
    std::ostringstream terms;
    for (const auto& [k, v] : loss.terms) terms << ' ' << k << '=' << v;
    fail("non-finite loss ", total_loss, " at step ", m.state.step, " (", terms.str(),
         "); stopped; the last good checkpoint is ", checkpoint_path(c.out_dir), " (try a lower optim.lr)");
  }
  m.optimiser.zero_grad();
  loss.total.backward();
  m.optimiser.step();
  ++m.state.step;
  StepResult r{loss.terms, lr};
  r.terms["loss"] = total_loss;
  return r;
}

// Temporary files of writes that a kill interrupted (nb/io/atomic_file.h names them .tmp.<pid>.<name>).
void remove_stale_temporaries(const std::string& dir) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
    if (entry.path().filename().string().rfind(".tmp.", 0) == 0) std::filesystem::remove(entry.path(), ec);
}

// After a resume, log.jsonl keeps only the lines up to the checkpoint's step (a kill after the last
// checkpoint leaves lines that the resumed run writes again).
void truncate_log(const std::string& path, long long step) {
  std::ifstream in(path);
  if (!in) return;
  std::vector<std::string> kept;
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.contains("step") && j["step"].is_number() && j["step"].get<long long>() <= step)
      kept.push_back(line);
  }
  in.close();
  write_file_atomic(path, [&](std::ostream& os) {
    for (const auto& line : kept) os << line << '\n';
  });
}

// log.jsonl: one line per log interval and per validated sequence, appended.
class RunLog {
 public:
  explicit RunLog(const std::string& path) : file_(path, std::ios::app) {
    if (!file_) fail("cannot open ", path, " for writing");
  }
  void line(const std::function<void(JsonWriter&)>& write) {
    JsonWriter json(file_, false);
    write(json);
    file_ << '\n' << std::flush;
  }

 private:
  std::ofstream file_;
};

}  // namespace

TrainResult train(const TrainConfig& c, bool resume) {
  namespace fs = std::filesystem;
  if (c.threads > 0) set_torch_threads(c.threads);
  const c10::Device device = select_device(c.device);
  torch::manual_seed(c.seed);
  const YAML::Node resolved = train_config_to_yaml(c);

  WindowDatasetOptions data = c.data;
  data.sequences = c.train_sequences;
  const WindowDataset dataset(data);
  WindowLoader loader(dataset, c.loader);
  const long long per_epoch = static_cast<long long>(loader.batches_per_epoch());
  const long long total = c.max_steps > 0 ? c.max_steps : per_epoch * c.epochs;
  std::vector<std::unique_ptr<KittiSequence>> val_seqs;
  for (const auto& s : c.val_sequences) val_seqs.push_back(std::make_unique<KittiSequence>(c.data.root, s));

  Model m(c, device, resume);
  TrainState& state = m.state;
  fs::create_directories(c.out_dir);
  remove_stale_temporaries(c.out_dir);
  const std::string log_path = (fs::path(c.out_dir) / "log.jsonl").string();
  if (resume) truncate_log(log_path, state.step);

  const auto [rss0, peak0] = process_memory_mib();
  std::cerr << "nb_train: device " << describe_device(device) << ", " << dataset.size() << " training windows, "
            << per_epoch << " steps/epoch, " << total << " steps" << (resume ? ", resuming at step " : "")
            << (resume ? std::to_string(state.step) : std::string()) << "\n"
            << "nb_train: depth net ResNet-" << c.depth.encoder_depth << " " << parameter_count(*m.depth)
            << " parameters, pose net " << parameter_count(*m.pose) << " parameters ("
            << 4.0 * static_cast<double>(parameter_count(*m.depth) + parameter_count(*m.pose)) / (1 << 20)
            << " MiB fp32); process memory " << rss0 << " MiB\n";

  RunLog log(log_path);
  const auto save = [&] { save_checkpoint(c.out_dir, m.depth, m.pose, m.optimiser, state, resolved); };
  TrainResult result;
  const auto validate = [&](size_t epoch) {
    result.validation.clear();
    for (const auto& seq : val_seqs) {
      const auto v = validate_sequence(m.depth, m.pose, *seq, validation_input(c, device));
      print_validation(v);
      write_kitti_poses((fs::path(c.out_dir) / ("val_" + v.sequence + ".txt")).string(), v.trajectory);
      log.line([&](JsonWriter& j) { log_validation(j, state.step, epoch, v); });
      result.validation.push_back(v);
    }
  };

  const StopSignals stop;
  const auto start_time = std::chrono::steady_clock::now();
  const auto minutes = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count() / 60.0;
  };
  ProgressBar bar("train", total, state.step);
  std::map<std::string, double> sums;
  int in_interval = 0;
  bool budget_spent = false, validated_last = false;

  while (state.step < total && !stop.received() && !budget_spent) {
    const size_t epoch = static_cast<size_t>(state.step / per_epoch);
    loader.start_epoch(epoch, static_cast<size_t>(state.step % per_epoch));
    while (state.step < total) {
      auto batch = loader.next();
      if (!batch) break;
      StepResult step;
      try {
        step = train_step(c, m, *batch, device, total);
      } catch (const Error&) {
        bar.break_line();
        throw;
      }
      validated_last = false;
      const double lr = step.lr;
      for (const auto& [k, v] : step.terms) sums[k] += v;
      ++in_interval;
      if (state.step % c.log_every == 0 || state.step == total) {
        std::map<std::string, double> means;
        for (const auto& [k, v] : sums) means[k] = v / in_interval;
        bar.update(state.step, means);
        result.losses.push_back(means["loss"]);
        log.line([&](JsonWriter& j) {
          j.begin_object().field("type", "train").field("step", state.step).field("epoch", epoch).field("lr", lr);
          for (const auto& [k, v] : means) j.field(k, v);
          j.field("it_per_s", bar.rate_per_second()).field("minutes", minutes()).end_object();
        });
        sums.clear();
        in_interval = 0;
      }
      if (state.step % c.checkpoint_every == 0) save();
      if (c.validate_every > 0 && state.step % c.validate_every == 0 && !val_seqs.empty()) {
        bar.break_line();
        validate(epoch);
        validated_last = true;
      }
      if (stop.received()) break;
      if (c.max_minutes > 0 && minutes() >= c.max_minutes) {
        budget_spent = true;
        break;
      }
    }
    if (c.validate_every == 0 && !val_seqs.empty() && !stop.received() && !validated_last) {
      bar.break_line();
      validate(epoch);
      validated_last = true;
    }
  }
  bar.break_line();
  save();
  if (!validated_last && !stop.received() && !val_seqs.empty()) validate(static_cast<size_t>(state.step / per_epoch));
  const auto [rss, peak] = process_memory_mib();
  const int signal = stop.received();
  std::cerr << "nb_train: " << (signal == SIGTERM ? "terminated" : signal ? "interrupted" : budget_spent ? "time budget spent" : "done")
            << " at step " << state.step << " after " << minutes() << " min; checkpoint " << checkpoint_path(c.out_dir)
            << "; peak memory " << peak << " MiB\n";
  result.steps = state.step;
  result.interrupted = signal != 0;
  result.stop_signal = signal;
  return result;
}

}  // namespace nb
