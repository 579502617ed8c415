// Distributed data-parallel training on loopback with Gloo: ranks end with the same model, the averaged
// gradient equals the combined batch's, and a missing or killed rank is a named error, not a hang.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "nb/base/error.h"
#include "nb/config/config_reader.h"
#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/models/eval_mode.h"
#include "nb/models/pose_net.h"
#include "nb/torch/window_loader.h"
#include "support/test_data.h"
#include "support/tiny_world.h"
#include "train/communicator.h"
#include "train/gradient_buckets.h"
#include "train/train_config.h"

namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kTinyConfig =
    (fs::path(__FILE__).parent_path().parent_path().parent_path() / "configs" / "tiny.yaml").string();
const std::string kTrain = std::string(NB_BINARY_DIR) + "/train/nb_train";

// A port that was free a moment ago (the kernel's choice for port 0).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    throw std::runtime_error("no free port");
  ::close(fd);
  return ntohs(a.sin_port);
}

// Starts `args` with extra environment variables, stdout and stderr into `log`.
pid_t spawn(const std::vector<std::string>& args, const std::vector<std::string>& env, const std::string& log) {
  std::vector<std::string> envs = env;
  for (char** e = environ; *e; ++e) envs.emplace_back(*e);
  std::vector<char*> argv, envp;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  for (const auto& e : envs) envp.push_back(const_cast<char*>(e.c_str()));
  argv.push_back(nullptr);
  envp.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    FILE* f = std::fopen(log.c_str(), "w");
    if (f) {
      ::dup2(fileno(f), 1);
      ::dup2(fileno(f), 2);
    }
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  return pid;
}

// Exit code of `pid`, or -1 if it is still running after `seconds` (it is then killed).
int wait_exit(pid_t pid, double seconds) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid)
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (Clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The lines of a log.jsonl, parsed; one that does not parse (still being written) is a discarded value.
std::vector<nlohmann::json> read_jsonl(const std::string& path) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(read_file(path));
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line, nullptr, false));
  return lines;
}

// A 40-frame synthetic sequence at the tiny preset's size, made once per test binary (a worker rank
// gets its parent's through NB_DIST_DATA).
const std::string& tiny_data() {
  static const std::string root = [] {
    if (const char* d = std::getenv("NB_DIST_DATA")) return std::string(d);
    const std::string dir = nb::test::temp_dir("dist_data");
    nb::test::write_tiny_sequence(dir);
    return dir;
  }();
  return root;
}

std::vector<std::string> rank_env(int rank, int world, int port) {
  return {"WORLD_SIZE=" + std::to_string(world), "RANK=" + std::to_string(rank), "MASTER_ADDR=127.0.0.1",
          "MASTER_PORT=" + std::to_string(port)};
}

std::vector<std::string> train_args(const std::string& out, long long steps, double timeout_s) {
  return {kTrain,           kTinyConfig,
          "--set",          "data.root=" + tiny_data(),
          "--set",          "out_dir=" + out,
          "--set",          "optim.max_steps=" + std::to_string(steps),
          "--set",          "data.val_sequences=[]",
          "--threads",      "1",
          "--set",          "log_every=2",
          "--set",          "checkpoint_every=1000",
          "--dist-timeout", std::to_string(timeout_s)};
}

std::string checksum_in(const std::string& log) {
  std::smatch m;
  const std::string text = read_file(log);
  return std::regex_search(text, m, std::regex("parameter checksum ([0-9a-f]{16})")) ? m[1].str() : "";
}

TEST(Distributed, TwoRanksTrainToIdenticalParameters) {
  const std::string dir = nb::test::temp_dir("dist_two_ranks");
  const int port = free_port();
  std::vector<pid_t> pids;
  for (int r = 0; r < 2; ++r)
    pids.push_back(
        spawn(train_args(dir + "/run", 6, 60), rank_env(r, 2, port), dir + "/rank" + std::to_string(r) + ".log"));
  for (int r = 0; r < 2; ++r)
    EXPECT_EQ(wait_exit(pids[r], 240), 0) << read_file(dir + "/rank" + std::to_string(r) + ".log");

  const std::string log0 = read_file(dir + "/rank0.log"), log1 = read_file(dir + "/rank1.log");
  // 40 frames give 38 windows of 3: 19 per rank, 9 batches of 2.
  EXPECT_NE(
      log0.find("rank 0 of 2: device cpu (1 threads), gloo, 19 training windows (its shard of 38), 9 steps/epoch"),
      std::string::npos)
      << log0;
  EXPECT_NE(
      log1.find("rank 1 of 2: device cpu (1 threads), gloo, 19 training windows (its shard of 38), 9 steps/epoch"),
      std::string::npos)
      << log1;
  const std::string sum0 = checksum_in(dir + "/rank0.log"), sum1 = checksum_in(dir + "/rank1.log");
  ASSERT_FALSE(sum0.empty()) << log0;
  EXPECT_EQ(sum0, sum1);
  // Rank 0 alone writes the run's files: one log line per interval, not one per rank.
  EXPECT_TRUE(fs::exists(dir + "/run/checkpoint.pt"));
  std::vector<long long> train_steps;
  for (const nlohmann::json& line : read_jsonl(dir + "/run/log.jsonl")) {
    EXPECT_TRUE(line.is_object()) << read_file(dir + "/run/log.jsonl");
    if (line.is_object() && line.value("type", "") == "train") train_steps.push_back(line.at("step").get<long long>());
  }
  EXPECT_EQ(train_steps, (std::vector<long long>{2, 4, 6}));  // log_every 2 of 6 steps

  // Resumed on both ranks from rank 0's checkpoint, they stay identical.
  pids.clear();
  const int port2 = free_port();
  for (int r = 0; r < 2; ++r) {
    auto args = train_args(dir + "/run", 8, 60);
    args.push_back("--resume");
    pids.push_back(spawn(args, rank_env(r, 2, port2), dir + "/resume" + std::to_string(r) + ".log"));
  }
  for (int r = 0; r < 2; ++r)
    EXPECT_EQ(wait_exit(pids[r], 240), 0) << read_file(dir + "/resume" + std::to_string(r) + ".log");
  EXPECT_NE(read_file(dir + "/resume1.log").find("resuming at step 6"), std::string::npos);
  const std::string r0 = checksum_in(dir + "/resume0.log");
  EXPECT_FALSE(r0.empty());
  EXPECT_EQ(r0, checksum_in(dir + "/resume1.log"));
  EXPECT_NE(r0, sum0);
}

TEST(Distributed, RankThatNeverJoinsIsNamedAfterTheTimeout) {
  const std::string dir = nb::test::temp_dir("dist_no_join");
  const auto start = Clock::now();
  const pid_t pid = spawn(train_args(dir + "/run", 4, 3), rank_env(0, 3, free_port()), dir + "/rank0.log");
  EXPECT_EQ(wait_exit(pid, 60), 1);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_LT(seconds, 30);
  const std::string log = read_file(dir + "/rank0.log");
  EXPECT_NE(log.find("ranks 1, 2 did not join within 3 s"), std::string::npos) << log;

  // A rank whose rank 0 never comes cannot reach the rendezvous.
  const pid_t lone = spawn(train_args(dir + "/run1", 4, 3), rank_env(1, 2, free_port()), dir + "/rank1.log");
  EXPECT_EQ(wait_exit(lone, 60), 1);
  EXPECT_NE(read_file(dir + "/rank1.log").find("cannot reach rank 0's rendezvous"), std::string::npos)
      << read_file(dir + "/rank1.log");
}

TEST(Distributed, KilledRankStopsThePeerWithAnError) {
  const std::string dir = nb::test::temp_dir("dist_killed");
  const int port = free_port();
  const double timeout = 20;
  std::vector<pid_t> pids;
  for (int r = 0; r < 2; ++r)
    pids.push_back(spawn(train_args(dir + "/run", 100000, timeout), rank_env(r, 2, port),
                         dir + "/rank" + std::to_string(r) + ".log"));
  // Wait until rank 0 has logged a step (both ranks are in the training loop), then kill rank 1.
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  const auto logged_step_2 = [&] {
    const std::vector<nlohmann::json> lines = read_jsonl(dir + "/run/log.jsonl");
    return std::any_of(lines.begin(), lines.end(),
                       [](const nlohmann::json& l) { return l.is_object() && l.value("step", -1) == 2; });
  };
  while (!logged_step_2() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(logged_step_2()) << read_file(dir + "/rank0.log");
  ::kill(pids[1], SIGKILL);
  ::waitpid(pids[1], nullptr, 0);
  const auto killed = Clock::now();
  EXPECT_EQ(wait_exit(pids[0], timeout + 30), 1);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - killed).count(), timeout + 15);
  const std::string log = read_file(dir + "/rank0.log");
  EXPECT_NE(log.find("lost rank 1 during"), std::string::npos) << log;
}

// A selection route too short for the metric (the tiny route, ~30 m, as 01) is refused by every rank,
// each naming it, well within the rendezvous timeout: not by rank 0 alone with the other one lost.
TEST(Distributed, ShortSelectionRouteRefusedByEveryRank) {
  const std::string dir = nb::test::temp_dir("dist_short_select");
  fs::copy(tiny_data(), dir + "/data", fs::copy_options::recursive);
  fs::copy(dir + "/data/sequences/00", dir + "/data/sequences/01", fs::copy_options::recursive);
  fs::copy_file(dir + "/data/poses/00.txt", dir + "/data/poses/01.txt");
  const int port = free_port();
  const double timeout = 60;
  const auto start = Clock::now();
  std::vector<pid_t> pids;
  for (int r = 0; r < 2; ++r) {
    auto args = train_args(dir + "/run", 4, timeout);
    for (const std::string& a :
         std::vector<std::string>{"--set", "data.root=" + dir + "/data", "--set", "data.select_sequences=[\"01\"]"})
      args.push_back(a);
    pids.push_back(spawn(args, rank_env(r, 2, port), dir + "/rank" + std::to_string(r) + ".log"));
  }
  for (int r = 0; r < 2; ++r) {
    const std::string log = dir + "/rank" + std::to_string(r) + ".log";
    EXPECT_EQ(wait_exit(pids[r], timeout + 30), 1) << read_file(log);
    EXPECT_NE(read_file(log).find("data.select_sequences: sequence 01 has"), std::string::npos) << read_file(log);
  }
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), timeout);
}

// Ranks started with different settings are refused before any step, naming the key that differs.
TEST(Distributed, RanksWithDifferentConfigsAreRefusedNamingTheKey) {
  const std::string dir = nb::test::temp_dir("dist_config_differs");
  const int port = free_port();
  const double timeout = 60;
  std::vector<pid_t> pids;
  for (int r = 0; r < 2; ++r) {
    auto args = train_args(dir + "/run" + std::to_string(r), 4, timeout);
    args.push_back("--set");
    args.push_back(r == 0 ? "optim.lr=0.001" : "optim.lr=0.002");
    pids.push_back(spawn(args, rank_env(r, 2, port), dir + "/rank" + std::to_string(r) + ".log"));
  }
  for (int r = 0; r < 2; ++r) {
    const std::string log = dir + "/rank" + std::to_string(r) + ".log";
    EXPECT_EQ(wait_exit(pids[r], timeout + 30), 1) << read_file(log);
    EXPECT_NE(read_file(log).find("resolved config differs"), std::string::npos) << read_file(log);
    EXPECT_NE(read_file(log).find("at 'optim.lr' ("), std::string::npos) << read_file(log);
  }
}

// The tiny preset's nets as train() builds them (same seed), their trainable parameters, and the
// windows of the tiny sequence.
struct TinyNets {
  nb::TrainConfig c;
  nb::DepthNet depth{nullptr};
  nb::PoseNet pose{nullptr};
  std::vector<torch::Tensor> params;
  std::unique_ptr<nb::WindowDataset> windows;
  TinyNets() {
    YAML::Node root = nb::load_yaml_file(kTinyConfig);
    c = nb::read_train_config(root, kTinyConfig);
    torch::manual_seed(c.seed);
    depth = nb::DepthNet(c.depth);
    pose = nb::PoseNet(c.pose);
    params = depth->parameters();
    for (const auto& p : pose->parameters()) params.push_back(p);
    nb::WindowDatasetOptions data = c.data;
    data.root = tiny_data();
    data.sequences = {"00"};
    windows = std::make_unique<nb::WindowDataset>(data);
  }
  // The window objective on the windows `indices`, batch-norm frozen (running statistics).
  nb::WindowLoss loss_on(const std::vector<size_t>& indices) {
    std::vector<nb::WindowSample> samples;
    for (size_t i : indices) samples.push_back(windows->get(i));
    const auto batch = nb::collate(samples);
    const nb::EvalMode frozen_depth(*depth), frozen_pose(*pose);
    const auto& f = batch.frames;
    const int64_t B = f.size(0), N = f.size(1), H = f.size(3), W = f.size(4);
    return nb::window_loss(batch, depth->forward(f.view({B * N, 3, H, W})), pose->forward(f.view({B, N * 3, H, W})),
                           c.loss);
  }
};

// The worker half of the gradient test below: runs when the parent starts this binary as one rank.
TEST(DistributedWorker, GradientProbe) {
  const char* out = std::getenv("NB_DIST_PROBE_OUT");
  if (!out) GTEST_SKIP() << "runs only as a rank of Distributed.AllReducedGradientIsTheCombinedBatchGradient";
  nb::DistributedOptions o = nb::distributed_options_from_env();
  o.timeout_s = 60;
  auto comm = nb::Communicator::connect(o, torch::kCPU, "gradient probe");
  TinyNets nets;
  nb::GradientBuckets buckets(nets.params, *comm, 1 << 20);  // small buckets: several collectives in flight
  const auto r = static_cast<size_t>(comm->rank());
  const auto loss = nets.loss_on({4 * r, 4 * r + 2});
  buckets.begin_step();
  loss.total.backward();
  buckets.finish();
  std::vector<torch::Tensor> grads;
  for (const auto& p : nets.params) grads.push_back(p.grad());
  torch::save(grads, out);
}

// The launcher's variables are read as whole numbers in range, each refused by name before any connection.
TEST(Distributed, MalformedEnvironmentIsNamed) {
  const std::pair<const char*, const char*> cases[] = {
      {"WORLD_SIZE", "two"}, {"WORLD_SIZE", "0"}, {"RANK", "-1"}, {"LOCAL_RANK", "1x"}, {"MASTER_PORT", "99999999999"}};
  for (const auto& [name, value] : cases) {
    setenv(name, value, 1);
    const std::string lo = std::string(name) == "WORLD_SIZE" || std::string(name) == "MASTER_PORT" ? "1" : "0";
    try {
      nb::distributed_options_from_env();
      ADD_FAILURE() << name << "=" << value << " accepted";
    } catch (const nb::Error& e) {
      EXPECT_EQ(std::string(e.what()),
                std::string(name) + ": expected a whole number from " + lo + " to 2147483647, got '" + value + "'");
    }
    unsetenv(name);
  }
}

TEST(Distributed, AllReducedGradientIsTheCombinedBatchGradient) {
  const std::string dir = nb::test::temp_dir("dist_gradient");
  const int port = free_port();
  tiny_data();
  std::vector<pid_t> pids;
  for (int r = 0; r < 2; ++r) {
    auto env = rank_env(r, 2, port);
    env.push_back("NB_DIST_PROBE_OUT=" + dir + "/grad" + std::to_string(r) + ".pt");
    env.push_back("NB_DIST_DATA=" + tiny_data());
    pids.push_back(spawn({"/proc/self/exe", "--gtest_filter=DistributedWorker.GradientProbe"}, env,
                         dir + "/rank" + std::to_string(r) + ".log"));
  }
  for (int r = 0; r < 2; ++r)
    ASSERT_EQ(wait_exit(pids[r], 240), 0) << read_file(dir + "/rank" + std::to_string(r) + ".log");

  // The same nets on the combined batch of both ranks' windows, in this process.
  TinyNets nets;
  auto& params = nets.params;
  // Gradients of the loss on `indices`, computed here.
  const auto gradients = [&](const std::vector<size_t>& indices) {
    for (auto& p : params) p.mutable_grad() = torch::Tensor();
    nets.loss_on(indices).total.backward();
    std::vector<torch::Tensor> g;
    for (const auto& p : params) g.push_back(p.grad().clone());
    return g;
  };
  const auto combined = gradients({0, 2, 4, 6});
  const auto half0 = gradients({0, 2}), half1 = gradients({4, 6});
  // Largest difference over the tensors, relative to each tensor's largest entry.
  const auto difference = [&](const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
    double worst = 0;
    for (size_t k = 0; k < a.size(); ++k)
      worst = std::max(worst, ((a[k] - b[k]).abs().max() / (b[k].abs().max() + 1e-12)).item<double>());
    return worst;
  };
  std::vector<torch::Tensor> mean_of_halves;
  for (size_t k = 0; k < params.size(); ++k) mean_of_halves.push_back((half0[k] + half1[k]) / 2);

  for (int r = 0; r < 2; ++r) {
    std::vector<torch::Tensor> grads;
    torch::load(grads, dir + "/grad" + std::to_string(r) + ".pt");
    ASSERT_EQ(grads.size(), params.size());
    // The communication is exact: what the ranks hold is the mean of their two local gradients.
    const double to_mean = difference(grads, mean_of_halves), to_combined = difference(grads, combined);
    std::cerr << "rank " << r << ": largest relative difference to the mean of the halves' gradients " << to_mean
              << ", to the combined batch's " << to_combined << "\n";
    EXPECT_EQ(to_mean, 0.0) << "rank " << r;
    // And that mean is the combined batch's gradient up to the photometric terms' masked means, which
    // divide by the valid pixels of the whole batch (a mean of per-rank means weighs ranks equally).
    EXPECT_LT(to_combined, 1e-4) << "rank " << r;
  }
}

}  // namespace
