#include "train/trainer.h"

#include <c10/core/impl/VirtualGuardImpl.h>
#include <torch/cuda.h>
#include <torch/optim/adam.h>
#include <torch/utils.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "nb/app/progress_bar.h"
#include "nb/base/error.h"
#include "nb/base/seconds_since.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"
#include "nb/io/pose_io.h"
#include "nb/io/run_lock.h"
#include "nb/losses/pose_distillation.h"
#include "nb/models/depth_net.h"
#include "nb/refine/pose_refinement.h"
#include "nb/torch/runtime.h"
#include "train/checkpoint.h"
#include "train/checkpoint_selection.h"
#include "train/communicator.h"
#include "train/gradient_buckets.h"
#include "train/validation.h"

namespace nb {
namespace {

std::atomic<int> g_stop_signal{0};
extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

// SIGINT (Ctrl-C) and SIGTERM (schedulers, kill) ask the loop to stop after the current step and save;
// the previous handlers come back on every exit path.
class StopSignals {
 public:
  StopSignals() : int_(std::signal(SIGINT, on_stop_signal)), term_(std::signal(SIGTERM, on_stop_signal)) {
    g_stop_signal = 0;
  }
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

int64_t parameter_count(const torch::nn::Module& m) {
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

nlohmann::ordered_json validation_json(long long step, size_t epoch, const SequenceValidation& v) {
  return {{"type", "val"},
          {"step", step},
          {"epoch", epoch},
          {"sequence", v.sequence},
          {"refined", v.refined},
          {"frames", v.none.frames},
          {"t_err_pct", v.none.t_err_pct},
          {"r_err_deg_per_100m", v.none.r_err_deg_per_100m},
          {"ate_m", v.none.ate_m},
          {"t_err_7dof_pct", v.seven_dof.t_err_pct},
          {"r_err_7dof_deg_per_100m", v.seven_dof.r_err_deg_per_100m},
          {"ate_7dof_m", v.seven_dof.ate_m},
          {"scale_7dof", v.seven_dof.scale},
          {"zero_motion_t_err_pct", v.zero_motion.t_err_pct},
          {"constant_velocity_t_err_pct", v.constant_velocity.t_err_pct},
          {"zero_motion_ate_m", v.zero_motion.ate_m},
          {"constant_velocity_ate_m", v.constant_velocity.ate_m},
          {"depth_frames", v.depth.frames},
          {"depth_abs_rel", v.depth.abs_rel},
          {"depth_rmse_m", v.depth.rmse},
          {"depth_a1", v.depth.a1},
          {"depth_median_ratio", v.depth.median_ratio},
          {"forward_slope", v.motion.forward.slope()},
          {"forward_corr", v.motion.forward.correlation()},
          {"forward_mean_ratio", v.motion.forward.mean_ratio()},
          {"yaw_slope", v.motion.yaw.slope_through_origin()},
          {"yaw_corr", v.motion.yaw.correlation_through_origin()}};
}

nlohmann::ordered_json train_json(long long step, size_t epoch, double lr, double pose_lr,
                                  const std::map<std::string, double>& means, double it_per_s, double minutes) {
  nlohmann::ordered_json line{{"type", "train"}, {"step", step}, {"epoch", epoch}, {"lr", lr}, {"pose_lr", pose_lr}};
  for (const auto& [k, v] : means) line[k] = v;
  line["it_per_s"] = it_per_s;
  line["minutes"] = minutes;
  return line;
}

// The loss terms of the steps since the last log line.
class LossSinceLastLog {
 public:
  void add(const std::map<std::string, double>& terms) {
    for (const auto& [k, v] : terms) sums_[k] += v;
    ++steps_;
  }
  // Their means; starts the next interval.
  std::map<std::string, double> take_means() {
    std::map<std::string, double> means;
    for (const auto& [k, v] : sums_) means[k] = v / steps_;
    sums_.clear();
    steps_ = 0;
    return means;
  }

 private:
  std::map<std::string, double> sums_;
  int steps_ = 0;
};

void print_validation(const SequenceValidation& v) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "val %s (%zu frames%s): t_err %.2f%% r_err %.2f deg/100m ATE %.2f m | 7-DoF: t_err %.2f%% ATE %.2f m "
                "scale %.3f | zero-motion t_err %.2f%%, const-velocity t_err %.2f%%",
                v.sequence.c_str(), v.none.frames, v.refined ? ", refined" : "", v.none.t_err_pct,
                v.none.r_err_deg_per_100m, v.none.ate_m, v.seven_dof.t_err_pct, v.seven_dof.ate_m, v.seven_dof.scale,
                v.zero_motion.t_err_pct, v.constant_velocity.t_err_pct);
  std::cerr << buf << '\n';
  std::snprintf(buf, sizeof buf,
                "val %s motion per frame, predicted vs true: forward slope %.2f corr %.2f mean ratio %.2f | "
                "yaw slope %.2f corr %.2f",
                v.sequence.c_str(), v.motion.forward.slope(), v.motion.forward.correlation(),
                v.motion.forward.mean_ratio(), v.motion.yaw.slope_through_origin(),
                v.motion.yaw.correlation_through_origin());
  std::cerr << buf << '\n';
  if (v.depth.frames > 0) {
    std::snprintf(buf, sizeof buf, "val %s depth (%zu frames): abs_rel %.3f rmse %.2f m a1 %.3f median gt/pred %.3f",
                  v.sequence.c_str(), v.depth.frames, v.depth.abs_rel, v.depth.rmse, v.depth.a1, v.depth.median_ratio);
    std::cerr << buf << '\n';
  }
}

// `refined`: with the test-time pose refinement of c.refine (nb_train --validate); the periodic validations
// of a training score the pose net alone, which costs seconds where the refinement costs minutes.
ValidationInput validation_input(const TrainConfig& c, const c10::Device& device, bool refined) {
  ValidationInput in;
  in.width = c.data.width;
  in.height = c.data.height;
  in.window = c.data.window;
  in.left_camera = c.data.left_camera;
  in.max_frames = c.val_max_frames;
  in.depth_frames = c.depth_eval_frames;
  in.device = device;
  if (refined) in.refine = c.refine;
  in.loss = c.loss;
  return in;
}

// data.val_sequences, then data.select_sequences (read_train_config refuses a route in both).
std::vector<std::string> validated_sequences(const TrainConfig& c) {
  std::vector<std::string> names = c.val_sequences;
  names.insert(names.end(), c.select_sequences.begin(), c.select_sequences.end());
  return names;
}

}  // namespace

std::vector<SequenceValidation> validate_checkpoint(const TrainConfig& c) {
  check_resume(c.out_dir, train_config_to_yaml(c), false);  // other nets than the checkpoint's: named keys
  const c10::Device device = select_device(c.device);
  DepthNet depth(c.depth);
  PoseNet pose(c.pose);
  load_checkpoint_nets(c.out_dir, depth, pose);
  depth->to(device);
  pose->to(device);
  std::vector<SequenceValidation> out;
  for (const auto& name : validated_sequences(c)) {
    out.push_back(validate_sequence(depth, pose, KittiSequence(c.data.root, name), validation_input(c, device, true)));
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

bool temporal_started(const TrainConfig& c, long long step, long long total) {
  return static_cast<double>(step) >= c.temporal_starts * static_cast<double>(total);
}

namespace {

// The nets and their optimiser, on the device, restored from the checkpoint when resuming.
struct TrainedNets {
  DepthNet depth;
  PoseNet pose;
  torch::optim::Adam optimiser;
  TrainState state;
  std::optional<WeightAverage> average;  // optim.ema_decay > 0, on the rank that validates and saves

  TrainedNets(const TrainConfig& c, const c10::Device& device, bool resume, bool rank0)
      : depth(c.depth),
        pose(c.pose),
        optimiser(param_groups(depth, pose, device), torch::optim::AdamOptions(c.lr).betas({c.beta1, c.beta2})) {
    if (rank0 && c.ema_decay > 0) average.emplace(depth, pose, device, c.ema_decay);
    if (resume) state = load_checkpoint(c.out_dir, depth, pose, optimiser, average ? &*average : nullptr);
  }
  // The nets that are validated and kept: the weight average where there is one.
  DepthNet& scored_depth() { return average ? average->depth : depth; }
  PoseNet& scored_pose() { return average ? average->pose : pose; }
  // Group 0 the depth net, group 1 the pose net (its lr is optim.pose_lr_scale times the depth net's).
  void set_lr(const TrainConfig& c, double lr) {
    auto& groups = optimiser.param_groups();
    static_cast<torch::optim::AdamOptions&>(groups.at(0).options()).lr(lr);
    static_cast<torch::optim::AdamOptions&>(groups.at(1).options()).lr(lr * c.pose_lr_scale);
  }
  std::vector<torch::Tensor> parameters() const {
    std::vector<torch::Tensor> params = depth->parameters();
    for (const auto& p : pose->parameters()) params.push_back(p);
    return params;
  }
  std::vector<torch::Tensor> buffers() const {
    std::vector<torch::Tensor> b = depth->buffers();
    for (const auto& t : pose->buffers()) b.push_back(t);
    return b;
  }
  static std::vector<torch::optim::OptimizerParamGroup> param_groups(DepthNet& depth, PoseNet& pose,
                                                                     const c10::Device& device) {
    depth->to(device);
    pose->to(device);
    return optimiser_groups(depth, pose);
  }
};

struct StepResult {
  std::map<std::string, double> terms;  // the loss terms and the total under "loss"
  double lr = 0;
};

// Replaces `total` and `terms` by their means over the ranks (one all-reduce), so every rank logs and
// guards the same figures.
void mean_over_ranks(Communicator& comm, double& total, std::map<std::string, double>& terms) {
  std::vector<double> values{total};
  for (const auto& [k, v] : terms) values.push_back(v);
  auto t = torch::tensor(values, torch::kFloat64).to(comm.device());
  comm.all_reduce_sum(t, "the loss all-reduce");
  t = t.cpu() / comm.world_size();
  total = t[0].item<double>();
  size_t i = 1;
  for (auto& [k, v] : terms) v = t[static_cast<int64_t>(i++)].item<double>();
}

// Data-parallel state of a distributed run: the communicator and the gradient buckets on the model.
struct DataParallel {
  std::unique_ptr<Communicator> comm;
  std::unique_ptr<GradientBuckets> buckets;
};

// One optimiser step on `batch` at the scheduled lr and pyramid level. A non-finite loss stops training
// before the update (the last checkpoint stays). Distributed: batch-norm buffers come from rank 0 first
// (DDP's broadcast_buffers; the statistics of a step are per rank), the gradients are averaged over ranks.
StepResult train_step(const TrainConfig& c, TrainedNets& m, const TrainBatch& batch, const c10::Device& device,
                      long long total, DataParallel& dp) {
  if (dp.comm) {
    auto buffers = m.buffers();
    dp.comm->broadcast(buffers, "the batch-norm buffer broadcast");
  }
  const double lr = scheduled_lr(c, m.state.step, total);
  m.set_lr(c, lr);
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
  if (!temporal_started(c, m.state.step, total))
    loss_options.temporal = loss_options.cycle = 0;  // the pose net gets no gradient
  WindowLoss loss = window_loss(data, disps, poses, loss_options);
  if (c.distill > 0 && temporal_started(c, m.state.step, total)) {
    const auto depth = disp_to_depth(disps[0].detach(), c.loss.min_depth, c.loss.max_depth).view({B, N, 1, H, W});
    const auto targets = direct_refined_poses(data.frames, depth, poses.detach(), data.K, c.refine.direct());
    const auto distill = pose_distillation_loss(poses, targets);
    loss.total = loss.total + c.distill * distill;
    loss.terms["distill"] = distill.item<double>();
  }
  double total_loss = loss.total.item<double>();
  if (dp.comm) mean_over_ranks(*dp.comm, total_loss, loss.terms);
  if (!std::isfinite(total_loss)) {
    std::ostringstream terms;
    for (const auto& [k, v] : loss.terms) terms << ' ' << k << '=' << v;
    fail("non-finite loss ", total_loss, " at step ", m.state.step, " (", terms.str(),
         "); stopped; the last good checkpoint is ", checkpoint_path(c.out_dir), " (try a lower optim.lr)");
  }
  m.optimiser.zero_grad();
  if (dp.buckets) dp.buckets->begin_step();
  loss.total.backward();
  if (dp.buckets) dp.buckets->finish();
  // Before loss.temporal_starts the pose net has no gradient, but the distributed reduction gives it
  // zeros; Adam would count those steps and start the pose net with moments of ~0 (a first step ~3x lr).
  if (!temporal_started(c, m.state.step, total))
    for (auto& p : m.pose->parameters()) p.mutable_grad() = torch::Tensor();
  m.optimiser.step();
  ++m.state.step;
  if (m.average) m.average->update(m.depth, m.pose, m.state.step);
  StepResult r{loss.terms, lr};
  r.terms["loss"] = total_loss;
  return r;
}

// log.jsonl keeps only the lines up to `step`: after a resume the checkpoint's (a kill after the last
// checkpoint leaves lines that the resumed run writes again), -1 for a fresh run (an earlier run's lines go).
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
  // Bytes that are not UTF-8 (in a sequence name) are replaced: a log line must not stop a run.
  void line(const nlohmann::ordered_json& json) {
    file_ << json.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << '\n' << std::flush;
  }

 private:
  std::ofstream file_;
};

// FNV-1a over bytes: a digest that is the same on every machine (std::hash is not).
uint64_t fnv1a(const void* data, size_t n, uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::string hex(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// One "key.path: value" line per setting of `node`, in the config's order.
void flatten(const YAML::Node& node, const std::string& prefix, std::string& out) {
  for (const auto& kv : node) {
    const std::string key = prefix + kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      flatten(kv.second, key + ".", out);
    } else {
      YAML::Emitter value;
      value << YAML::Flow << kv.second;
      out += key + ": " + value.c_str() + "\n";
    }
  }
}

// What every rank must agree on: the resolved config without the keys that may differ per machine, as
// flattened lines, so that a rank whose config differs can be told which key (Communicator::connect).
std::string config_fingerprint(const YAML::Node& resolved) {
  YAML::Node f = YAML::Clone(resolved);
  f.remove("out_dir");
  f.remove("threads");
  if (f["data"]) f["data"].remove("root");
  std::string lines;
  flatten(f, "", lines);
  return lines;
}

// Digest of every parameter's bytes: equal on all ranks when they hold the same weights. (Buffers are
// not: each rank's last forward updated the batch-norm statistics from its own batch.)
std::string parameter_checksum(const TrainedNets& m) {
  uint64_t h = 1469598103934665603ull;
  for (const auto& t : m.parameters()) {
    const auto c = t.detach().cpu().contiguous();
    h = fnv1a(c.data_ptr(), static_cast<size_t>(c.numel()) * c.element_size(), h);
  }
  return hex(h);
}

// Rank 0's `value`; true on every rank when some rank's own value differs from it.
std::pair<double, bool> rank0_value_differs(Communicator& comm, double value, const std::string& what) {
  std::vector<torch::Tensor> t{torch::tensor({value}, torch::kFloat64).to(comm.device())};
  comm.broadcast(t, what);
  const double value0 = t[0].item<double>();
  return {value0, any_rank(&comm, value0 != value, what)};
}

// Every rank starts from rank 0's parameters and buffers (as DDP does) at the same step, on a dataset
// of the same size (else the ranks' epochs would end at different steps), then hooks the gradient
// buckets onto the parameters.
void start_data_parallel(DataParallel& dp, TrainedNets& m, size_t windows) {
  auto& comm = *dp.comm;
  const auto [windows0, data_differs] =
      rank0_value_differs(comm, static_cast<double>(windows), "the start-up dataset check");
  if (data_differs)
    fail("the ranks read different training data (rank ", comm.rank(), ": ", windows,
         " windows, rank 0: ", static_cast<size_t>(windows0), "): every rank needs the same sequences under data.root");
  auto params = m.parameters();
  auto all = params;
  for (const auto& b : m.buffers()) all.push_back(b);
  comm.broadcast(all, "the start-up parameter broadcast");
  const auto [step0, step_differs] =
      rank0_value_differs(comm, static_cast<double>(m.state.step), "the start-up step check");
  if (step_differs)
    fail("the ranks resumed at different steps (rank ", comm.rank(), ": ", m.state.step,
         ", rank 0: ", static_cast<long long>(step0), "): every rank needs the same checkpoint (a shared out_dir)");
  dp.buckets = std::make_unique<GradientBuckets>(params, comm);
}

// The config's device; a distributed rank on CUDA takes the GPU of its local rank.
c10::Device training_device(const TrainConfig& c, const DistributedOptions& dist) {
  const c10::Device device = select_device(c.device);
  if (!device.is_cuda() || !dist.enabled()) return device;
  const int gpus = static_cast<int>(torch::cuda::device_count());
  const int local = dist.local_rank >= 0 ? dist.local_rank : dist.rank % gpus;
  if (local >= gpus) fail("local rank ", local, " but this machine has ", gpus, " GPU(s)");
  const c10::Device gpu(c10::kCUDA, static_cast<c10::DeviceIndex>(local));
  c10::impl::VirtualGuardImpl(c10::kCUDA).setDevice(gpu);  // ops on "the current GPU" use this one
  return gpu;
}

// The start-up lines: every rank its shard, rank 0 the nets and memory.
void print_start(const TrainConfig& c, const TrainedNets& m, const DataParallel& dp, const WindowLoader& loader,
                 size_t windows, const c10::Device& device, long long per_epoch, long long total, bool resume,
                 const std::string& rank_label) {
  const int world = dp.comm ? dp.comm->world_size() : 1;
  std::cerr << rank_label << "device " << describe_device(device) << (dp.comm ? ", " + dp.comm->backend() : "") << ", "
            << loader.shard_size() << " training windows"
            << (dp.comm ? " (its shard of " + std::to_string(windows) + ")" : "") << ", " << per_epoch
            << " steps/epoch, " << total << " steps" << (resume ? ", resuming at step " : "")
            << (resume ? std::to_string(m.state.step) : std::string()) << "\n";
  if (dp.comm && dp.comm->rank() != 0) return;
  const auto [rss0, peak0] = process_memory_mib();
  std::cerr << "nb_train: depth net ResNet-" << c.depth.encoder_depth << " " << parameter_count(*m.depth)
            << " parameters, pose net " << parameter_count(*m.pose) << " parameters ("
            << 4.0 * static_cast<double>(parameter_count(*m.depth) + parameter_count(*m.pose)) / (1 << 20)
            << " MiB fp32); process memory " << rss0 << " MiB"
            << (dp.comm ? "; effective batch " + std::to_string(world * c.loader.batch_size) + " over " +
                              std::to_string(world) + " ranks, " + std::to_string(dp.buckets->bucket_count()) +
                              " gradient buckets"
                        : std::string())
            << (m.average ? "; validated, kept and saved: the weight average (optim.ema_decay " +
                                std::to_string(c.ema_decay) + ")"
                          : std::string())
            << "\n";
}

// The validated sequences, opened and checked before the first step: rank 0 keeps them; every rank checks
// the selection routes, so each names a refusal (not only rank 0, leaving the others waiting).
std::vector<std::unique_ptr<KittiSequence>> opened_validation_sequences(const TrainConfig& c, const c10::Device& device,
                                                                        bool rank0) {
  std::vector<std::unique_ptr<KittiSequence>> out;
  for (const auto& s : validated_sequences(c)) {
    const bool select = std::find(c.select_sequences.begin(), c.select_sequences.end(), s) != c.select_sequences.end();
    if (!rank0 && !select) continue;
    auto seq = std::make_unique<KittiSequence>(c.data.root, s);
    check_validation_sequence(*seq, validation_input(c, device, false));
    if (select) CheckpointSelection::check_route(*seq, static_cast<size_t>(c.val_max_frames));
    if (rank0) out.push_back(std::move(seq));
  }
  return out;
}

// Rank 0's outputs of a run (the other ranks write none): the checkpoint, the kept best/, log.jsonl and the
// validations, with the run lock on out_dir, taken before anything there is written.
class RunOutputs {
 public:
  RunOutputs(const TrainConfig& c, const YAML::Node& resolved, TrainedNets& m, DataParallel& dp,
             const c10::Device& device, bool rank0, bool resume, std::vector<std::unique_ptr<KittiSequence>> val_seqs)
      : c_(c),
        resolved_(resolved),
        m_(m),
        dp_(dp),
        device_(device),
        lead_(rank0),
        val_seqs_(std::move(val_seqs)),
        earlier_best_(rank0 && !resume),
        saved_step_(resume ? m.state.step : -1) {
    if (!rank0) return;
    const std::string log_path = (std::filesystem::path(c.out_dir) / "log.jsonl").string();
    create_output_dir(c.out_dir);
    lock_.emplace(c.out_dir);
    const auto in_out_dir = [&](const char* file) {
      return NamedPath{"out_dir", (std::filesystem::path(c.out_dir) / file).string()};
    };
    refuse_linked_outputs({in_out_dir("checkpoint.pt"), in_out_dir("config.yaml"), in_out_dir("log.jsonl")});
    refuse_links_below(best_checkpoint_dir(c.out_dir), "out_dir");
    remove_stale_temporaries(c.out_dir);
    remove_stale_temporaries(best_checkpoint_dir(c.out_dir));  // no such folder: nothing to remove
    truncate_log(log_path, resume ? m.state.step : -1);
    if (!c.select_sequences.empty()) {
      selection_.emplace(c.select_sequences, c.out_dir, c.val_max_frames);
      if (resume) selection_->restore(m.state.step);
    }
    log_.emplace(log_path);
  }

  // The checkpoint of the step reached (once per step). A fresh run removes an earlier run's best/ when it
  // first saves (a run refused at start-up keeps it).
  void save() {
    if (!lead_ || saved_step_ == m_.state.step) return;
    if (earlier_best_) remove_earlier_best(c_.out_dir);
    earlier_best_ = false;
    save_checkpoint(c_.out_dir, m_.depth, m_.pose, m_.optimiser, m_.state, resolved_,
                    m_.average ? &*m_.average : nullptr);
    saved_step_ = m_.state.step;
  }

  // Rank 0 validates (trajectories val_<seq>.txt, log lines, best/); every rank meets at the barrier.
  void validate(size_t epoch, TrainResult& result) {
    result.validation.clear();
    for (const auto& seq : val_seqs_) {
      const auto v = validate_sequence(m_.scored_depth(), m_.scored_pose(), *seq, validation_input(c_, device_, false));
      print_validation(v);
      write_kitti_poses((std::filesystem::path(c_.out_dir) / ("val_" + v.sequence + ".txt")).string(), v.trajectory);
      log_->line(validation_json(m_.state.step, epoch, v));
      result.validation.push_back(v);
    }
    if (selection_) keep_best(epoch, result);
    if (dp_.comm) dp_.comm->barrier("waiting for rank 0's validation");
  }

  void log_line(const nlohmann::json& line) {
    if (log_) log_->line(line);
  }
  const std::optional<CheckpointSelection>& selection() const { return selection_; }

 private:
  // After a validation: the nets are kept in best/ when their mean t_err on the selection split is the lowest yet.
  void keep_best(size_t epoch, const TrainResult& result) {
    const double score = selection_->score(result.validation);
    const bool best = selection_->offer(m_.state.step, score);
    if (best) {
      save();  // the run's checkpoint first: best/ is never of a later step than the one a resume starts from
      TrainState kept = m_.state;
      kept.selection_t_err_pct = score;
      kept.selection_sequences = selection_->names();
      create_output_dir(selection_->dir());
      save_checkpoint(selection_->dir(), m_.depth, m_.pose, m_.optimiser, kept, resolved_,
                      m_.average ? &*m_.average : nullptr);
    }
    char line[256];
    std::snprintf(line, sizeof line, "select: mean t_err %.2f%% on %s; kept: step %lld (%.2f%%)%s", score,
                  selection_->names().c_str(), selection_->best_step(), selection_->best_score(),
                  best ? ", this one" : "");
    std::cerr << line << '\n';
    log_->line({{"type", "select"},
                {"step", m_.state.step},
                {"epoch", epoch},
                {"sequences", selection_->names()},
                {"t_err_pct", score},
                {"best_step", selection_->best_step()},
                {"best_t_err_pct", selection_->best_score()}});
  }

  const TrainConfig& c_;
  const YAML::Node& resolved_;
  TrainedNets& m_;
  DataParallel& dp_;
  const c10::Device device_;
  const bool lead_;
  std::vector<std::unique_ptr<KittiSequence>> val_seqs_;
  std::optional<RunLock> lock_;
  std::optional<CheckpointSelection> selection_;
  std::optional<RunLog> log_;
  bool earlier_best_;
  long long saved_step_;
};

// Why the step loop ended.
struct LoopEnd {
  bool stopping = false, budget_spent = false, validated_last = false;
};

// The steps from the one reached to `total`, epoch by epoch: losses logged every log_every steps, validations
// and checkpoints on their schedules; every rank stops at the same step (a signal on any rank, or any rank's
// clock past the budget).
LoopEnd run_steps(const TrainConfig& c, TrainedNets& m, WindowLoader& loader, DataParallel& dp, RunOutputs& outputs,
                  const c10::Device& device, long long per_epoch, long long total, bool validating, TrainResult& result,
                  const StopSignals& stop, const std::function<double()>& minutes, std::optional<ProgressBar>& bar) {
  TrainState& state = m.state;
  const auto break_line = [&] {
    if (bar) bar->break_line();
  };
  LossSinceLastLog interval;
  LoopEnd end;
  while (state.step < total && !end.stopping && !end.budget_spent) {
    const size_t epoch = static_cast<size_t>(state.step / per_epoch);
    loader.start_epoch(epoch, static_cast<size_t>(state.step % per_epoch));
    while (state.step < total) {
      auto batch = loader.next();
      if (!batch) break;
      StepResult step;
      try {
        step = train_step(c, m, *batch, device, total, dp);
      } catch (const Error&) {
        break_line();
        throw;
      }
      end.validated_last = false;
      interval.add(step.terms);
      if (state.step % c.log_every == 0 || state.step == total) {
        const auto means = interval.take_means();
        result.losses.push_back(means.at("loss"));
        if (bar) {
          bar->update(state.step, means);
          outputs.log_line(train_json(state.step, epoch, step.lr, step.lr * c.pose_lr_scale, means,
                                      bar->rate_per_second(), minutes()));
        }
      }
      if (c.validate_every > 0 && state.step % c.validate_every == 0 && validating) {
        break_line();
        outputs.validate(epoch, result);
        end.validated_last = true;
      }
      if (state.step % c.checkpoint_every == 0)
        outputs.save();  // after the validation: a kill during it loses no candidate
      end.stopping = any_rank(dp.comm.get(), stop.received() != 0, "the stop-signal check");
      if (end.stopping) break;
      if (any_rank(dp.comm.get(), c.max_minutes > 0 && minutes() >= c.max_minutes, "the time-budget check")) {
        end.budget_spent = true;
        break;
      }
    }
    if (c.validate_every == 0 && validating && !end.stopping && !end.validated_last) {
      break_line();
      outputs.validate(epoch, result);
      end.validated_last = true;
    }
  }
  break_line();
  return end;
}

// The closing line: how the run ended, where its checkpoints are, its peak memory.
void print_end(const std::string& rank_label, int signal, bool budget_spent, const TrainConfig& c, const TrainedNets& m,
               const DataParallel& dp, const std::optional<CheckpointSelection>& selection, double minutes,
               bool rank0) {
  const auto [rss, peak] = process_memory_mib();
  std::cerr << rank_label
            << (signal == SIGTERM ? "terminated"
                : signal          ? "interrupted"
                : budget_spent    ? "time budget spent"
                                  : "done")
            << " at step " << m.state.step << " after " << minutes << " min"
            << (rank0 ? "; checkpoint " + checkpoint_path(c.out_dir) : std::string())
            << (selection && selection->best_step() >= 0
                    ? "; kept (best on " + selection->names() + "): " + checkpoint_path(selection->dir()) + ", step " +
                          std::to_string(selection->best_step())
                    : std::string())
            << "; peak memory " << peak << " MiB"
            << (dp.comm ? "; parameter checksum " + parameter_checksum(m) : std::string()) << "\n";
}

}  // namespace

TrainResult train(const TrainConfig& c, bool resume, const DistributedOptions& dist) {
  if (c.threads > 0) set_torch_threads(c.threads);
  const c10::Device device = training_device(c, dist);
  torch::manual_seed(c.seed);
  const YAML::Node resolved = train_config_to_yaml(c);

  DataParallel dp;
  if (dist.enabled()) dp.comm = Communicator::connect(dist, device, config_fingerprint(resolved));
  const int rank = dp.comm ? dp.comm->rank() : 0, world = dp.comm ? dp.comm->world_size() : 1;
  const bool rank0 = rank == 0;                          // checkpoints, logs and validation come from rank 0 only
  if (resume) check_resume(c.out_dir, resolved, rank0);  // a changed net is refused before anything is written

  WindowDatasetOptions data = c.data;
  data.sequences = c.train_sequences;
  const WindowDataset dataset(data);
  LoaderOptions loader_options = c.loader;
  loader_options.rank = rank;
  loader_options.world_size = world;
  WindowLoader loader(dataset, loader_options);
  const long long per_epoch = static_cast<long long>(loader.batches_per_epoch());
  const long long total = c.max_steps > 0 ? c.max_steps : per_epoch * c.epochs;
  auto val_seqs = opened_validation_sequences(c, device, rank0);
  const bool validating = !validated_sequences(c).empty();  // the same on every rank: they meet at its barrier

  TrainedNets m(c, device, resume, rank0);
  if (dp.comm) start_data_parallel(dp, m, dataset.size());
  RunOutputs outputs(c, resolved, m, dp, device, rank0, resume, std::move(val_seqs));
  const std::string rank_label =
      dp.comm ? "nb_train: rank " + std::to_string(rank) + " of " + std::to_string(world) + ": " : "nb_train: ";
  print_start(c, m, dp, loader, dataset.size(), device, per_epoch, total, resume, rank_label);

  const StopSignals stop;
  const auto start_time = std::chrono::steady_clock::now();
  const std::function<double()> minutes = [&] { return seconds_since(start_time) / 60.0; };
  std::optional<ProgressBar> bar;
  if (rank0) bar.emplace("train", total, m.state.step);
  TrainResult result;
  const LoopEnd end =
      run_steps(c, m, loader, dp, outputs, device, per_epoch, total, validating, result, stop, minutes, bar);
  outputs.save();
  if (!end.validated_last && !end.stopping && validating)
    outputs.validate(static_cast<size_t>(m.state.step / per_epoch), result);
  // A rank stopped by a peer's signal reports SIGTERM: it was told to stop.
  const int signal = end.stopping ? (stop.received() ? stop.received() : SIGTERM) : 0;
  print_end(rank_label, signal, end.budget_spent, c, m, dp, outputs.selection(), minutes(), rank0);
  result.steps = m.state.step;
  if (outputs.selection()) {
    result.best_step = outputs.selection()->best_step();
    result.best_t_err_pct = outputs.selection()->best_score();
  }
  result.interrupted = signal != 0;
  result.stop_signal = signal;
  return result;
}

}  // namespace nb
