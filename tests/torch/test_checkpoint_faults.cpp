// Training state under faults, as nb_train meets them (the built binary on the tiny preset, a few steps):
// SIGKILL during a save, a kill between the checkpoint's and config.yaml's renames, a full disk, SIGTERM,
// a resume that changes the nets, and a non-finite loss.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <torch/script.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "nb/config/config_reader.h"
#include "support/error_message.h"
#include "support/test_data.h"
#include "support/tiny_world.h"
#include "train/checkpoint.h"
#include "train/train_config.h"

namespace {
namespace fs = std::filesystem;

const std::string kBin = NB_BINARY_DIR;
const std::string kTiny =
    (fs::path(__FILE__).parent_path().parent_path().parent_path() / "configs" / "tiny.yaml").string();

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every file in `dir` with its bytes.
std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files[e.path().filename().string()] = slurp(e.path().string());
  return files;
}

// The temporary files of interrupted atomic writes (nb/io/atomic_file.h) left in `dir`.
std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(".tmp.", 0) == 0) names.push_back(e.path().filename().string());
  return names;
}

// The synthetic sequence every test trains on (the tiny preset's 128x64, 40 frames), made once.
const std::string& data_root() {
  static const std::string root = [] {
    const std::string dir = nb::test::temp_dir("checkpoint_faults_data");
    nb::test::write_tiny_sequence(dir);
    return dir;
  }();
  return root;
}

// nb_train on `config` (the tiny preset), into `out`, without validation, logging every step.
std::string nb_train(const std::string& out, const std::string& args, const std::string& config = kTiny) {
  return kBin + "/train/nb_train " + config + " --threads 2 --set data.root=" + data_root() + " --set out_dir=" + out +
         " --set 'data.val_sequences=[]' --set log_every=1 " + args;
}

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

// Runs `cmd` to the end, output to `log`; returns its exit code.
int run(const std::string& cmd, const std::string& log) {
  return exit_code(std::system((cmd + " > " + log + " 2>&1").c_str()));
}

// Starts `cmd` (output to `log`) as a child whose pid is the command's own. file_size_limit > 0 caps the
// files it writes (RLIMIT_FSIZE with SIGXFSZ ignored: writes beyond fail with EFBIG, as on a full disk).
pid_t spawn(const std::string& cmd, const std::string& log, rlim_t file_size_limit = 0) {
  const std::string line = "exec " + cmd + " > " + log + " 2>&1";
  const rlimit limit{file_size_limit, file_size_limit};
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (file_size_limit > 0) {
      ::signal(SIGXFSZ, SIG_IGN);  // kept across exec
      ::setrlimit(RLIMIT_FSIZE, &limit);
    }
    ::execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return exit_code(status);
}

// Polls `ready` every millisecond for up to `seconds` while the child `pid` runs (it is not reaped).
bool wait_for(pid_t pid, const std::function<bool()>& ready, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    siginfo_t info{};
    if (::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return ready();
}

// The steps of log.jsonl's lines, in order (a line being written is left out).
std::vector<long long> logged_steps(const std::string& out) {
  std::vector<long long> steps;
  std::ifstream in(out + "/log.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded()) steps.push_back(j["step"].get<long long>());
  }
  return steps;
}

// The nets of the checkpoint's own config, restored from it.
struct Restored {
  nb::TrainConfig config;
  nb::DepthNet depth;
  nb::PoseNet pose;
  torch::optim::Adam adam;
  long long step;
  explicit Restored(const std::string& out)
      : config(nb::read_train_config(nb::read_checkpoint_config(out), nb::checkpoint_path(out))),
        depth(config.depth),
        pose(config.pose),
        adam(nb::optimiser_groups(depth, pose), torch::optim::AdamOptions(config.lr)),
        step(nb::load_checkpoint(out, depth, pose, adam).step) {}
};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// SIGKILL while checkpoint.pt's temporary file is being written: the previous checkpoint loads whole
// (nets, Adam, step), and a resume removes the temporary, truncates the log and continues from its step.
TEST(CheckpointFaults, KillDuringSaveKeepsTheLastCheckpointAndResumeCleansUp) {
  const std::string dir = nb::test::temp_dir("ckf_kill_save"), out = dir + "/run";
  const pid_t pid = spawn(nb_train(out, "--set optim.max_steps=1000 --set checkpoint_every=1"), dir + "/train.log");
  const std::string tmp = out + "/.tmp." + std::to_string(pid) + ".checkpoint.pt";
  const bool caught = wait_for(
      pid, [&] { return fs::exists(out + "/checkpoint.pt") && fs::exists(tmp); }, 120);
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_exit(pid), 128 + SIGKILL);
  ASSERT_TRUE(caught) << slurp(dir + "/train.log");
  ASSERT_TRUE(fs::exists(tmp)) << "the kill came after the rename";

  const long long step = Restored(out).step;
  EXPECT_GE(step, 1);
  const std::string log = dir + "/resume.log";
  ASSERT_EQ(run(nb_train(out, "--resume --set optim.max_steps=" + std::to_string(step + 1)), log), 0) << slurp(log);
  EXPECT_TRUE(contains(slurp(log), "resuming at step " + std::to_string(step))) << slurp(log);
  EXPECT_TRUE(temporaries(out).empty());
  EXPECT_EQ(Restored(out).step, step + 1);
  std::vector<long long> expected(static_cast<size_t>(step + 1));
  for (size_t i = 0; i < expected.size(); ++i) expected[i] = static_cast<long long>(i) + 1;
  EXPECT_EQ(logged_steps(out), expected);  // the lines after the checkpoint's step are written once, again
  fs::remove_all(dir);
}

// A kill between the two renames leaves checkpoint.pt at step 2 beside config.yaml of step 1. The
// archive holds its own config, so export, resume and the config read from a checkpoint ignore the
// stale file, and a resume rewrites it.
TEST(CheckpointFaults, StaleConfigYamlIsIgnoredAndRepaired) {
  const std::string dir = nb::test::temp_dir("ckf_stale_config"), out = dir + "/run", log = dir + "/log.txt";
  const std::string config_yaml = out + "/config.yaml";
  ASSERT_EQ(run(nb_train(out, "--set optim.max_steps=1"), log), 0) << slurp(log);
  const std::string stale = slurp(config_yaml);
  ASSERT_EQ(run(nb_train(out, "--resume --set optim.max_steps=2"), log), 0) << slurp(log);
  const std::string fresh = slurp(config_yaml);
  ASSERT_NE(fresh, stale);
  std::ofstream(config_yaml) << stale;

  EXPECT_EQ(nb::read_checkpoint_config(out)["optim"]["max_steps"].as<long long>(), 2);
  ASSERT_EQ(run(kBin + "/train/nb_export --checkpoint " + out + " --out " + dir + "/model", log), 0) << slurp(log);
  EXPECT_TRUE(contains(slurp(log), "step 2 of")) << slurp(log);
  const auto meta = nlohmann::json::parse(torch::jit::load(dir + "/model/pose_net.pt").attr("metadata").toStringRef());
  EXPECT_EQ(meta["training_config"]["optim"]["max_steps"].get<double>(), 2.0);

  nb::check_resume(out, nb::read_checkpoint_config(out), true);
  EXPECT_EQ(slurp(config_yaml), fresh);

  std::ofstream(config_yaml) << stale;
  ASSERT_EQ(run(nb_train(out, "--resume --set optim.max_steps=3"), log), 0) << slurp(log);
  EXPECT_TRUE(contains(slurp(log), "resuming at step 2")) << slurp(log);
  EXPECT_EQ(Restored(out).step, 3);
  EXPECT_TRUE(contains(slurp(config_yaml), "(step 3;"));
  fs::remove_all(dir);
}

// Checkpoints written before the config moved into the archive still read theirs from config.yaml.
TEST(CheckpointFaults, ArchiveWithoutStoredConfigFallsBackToConfigYaml) {
  const std::string dir = nb::test::temp_dir("ckf_old_archive");
  torch::serialize::OutputArchive old;
  old.write("step", torch::tensor(int64_t{7}));
  old.save_to(nb::checkpoint_path(dir));
  std::ofstream(dir + "/config.yaml") << "optim: {max_steps: 7}\n";
  EXPECT_EQ(nb::read_checkpoint_config(dir)["optim"]["max_steps"].as<int>(), 7);
  fs::remove_all(dir);
}

// Writes that fail (EFBIG here, ENOSPC on a full disk) while saving: nb_train stops with exit code 1 and
// the path and cause (it used to die of SIGABRT inside torch's writer), the previous checkpoint and its
// config.yaml stay byte for byte, and no temporary file is left.
TEST(CheckpointFaults, FullDiskStopsWithTheCauseAndKeepsTheLastCheckpoint) {
  const std::string dir = nb::test::temp_dir("ckf_full_disk"), out = dir + "/run", log = dir + "/log.txt";
  ASSERT_EQ(run(nb_train(out, "--set optim.max_steps=1"), log), 0) << slurp(log);
  const auto before = snapshot(out);
  const rlim_t half = static_cast<rlim_t>(fs::file_size(out + "/checkpoint.pt") / 2);
  EXPECT_EQ(wait_exit(spawn(nb_train(out, "--resume --set optim.max_steps=3"), log, half)), 1) << slurp(log);
  EXPECT_TRUE(contains(slurp(log), "cannot write checkpoint " + out + "/checkpoint.pt: File too large")) << slurp(log);
  EXPECT_TRUE(temporaries(out).empty());
  auto after = snapshot(out);
  after.erase("log.jsonl");  // it holds the lines of steps 2 and 3 now
  for (const char* file : {"checkpoint.pt", "config.yaml"}) EXPECT_TRUE(after[file] == before.at(file)) << file;
  EXPECT_EQ(Restored(out).step, 1);
  fs::remove_all(dir);
}

// SIGTERM (a scheduler's stop): a checkpoint at the step reached, exit code 143.
TEST(CheckpointFaults, SigtermSavesAtTheStepReachedAndExits143) {
  const std::string dir = nb::test::temp_dir("ckf_sigterm"), out = dir + "/run", log = dir + "/log.txt";
  const pid_t pid = spawn(nb_train(out, "--set optim.max_steps=1000 --set checkpoint_every=1000"), log);
  const bool started = wait_for(
      pid, [&] { return logged_steps(out).size() >= 2; }, 120);
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 143) << slurp(log);
  ASSERT_TRUE(started) << slurp(log);
  const std::string text = slurp(log);
  const auto at = text.find("terminated at step ");
  ASSERT_NE(at, std::string::npos) << text;
  const long long step = std::stoll(text.substr(at + 19));
  EXPECT_GE(step, 2);
  EXPECT_LT(step, 1000);
  EXPECT_EQ(Restored(out).step, step);
  EXPECT_EQ(logged_steps(out).back(), step);
  fs::remove_all(dir);
}

// --resume with other nets (window 4 on a window-3 checkpoint, ResNet-34 on ResNet-18) is refused before
// anything is written, naming each key that differs and only those.
TEST(CheckpointFaults, ResumeWithChangedNetworksIsRefusedBeforeWriting) {
  const std::string dir = nb::test::temp_dir("ckf_changed_nets"), out = dir + "/run", log = dir + "/log.txt";
  ASSERT_EQ(run(nb_train(out, "--set optim.max_steps=1"), log), 0) << slurp(log);
  const auto before = snapshot(out);
  EXPECT_EQ(
      run(nb_train(out, "--resume --set optim.max_steps=2 --set data.window=4 --set model.encoder_depth=34"), log), 1);
  const std::string text = slurp(log);
  EXPECT_TRUE(contains(text, "cannot resume from " + out + "/checkpoint.pt")) << text;
  EXPECT_TRUE(contains(text, "data.window 4 (checkpoint: 3)")) << text;
  EXPECT_TRUE(contains(text, "model.encoder_depth 34 (checkpoint: 18)")) << text;
  EXPECT_FALSE(contains(text, "data.width")) << text;
  EXPECT_TRUE(snapshot(out) == before) << "files in " << out << " changed";
  fs::remove_all(dir);
}

// A loss that turns non-finite (lr 1, sign-like Adam steps, a huge cycle weight) stops nb_train with the
// step and the last good checkpoint, which stays as it was; a non-finite weight is never saved.
TEST(CheckpointFaults, NonFiniteLossStopsAndKeepsTheLastGoodCheckpoint) {
  const std::string dir = nb::test::temp_dir("ckf_nan"), out = dir + "/run", log = dir + "/log.txt";
  ASSERT_EQ(run(nb_train(out, "--set optim.max_steps=2"), log), 0) << slurp(log);
  const std::string good = slurp(out + "/checkpoint.pt");
  const std::string diverging = dir + "/diverging.yaml";
  std::ofstream(diverging) << "base: " << kTiny << "\noptim: {lr: 1.0, beta1: 0.0, beta2: 0.0}\nloss: {cycle: 1.0e6}\n";
  EXPECT_EQ(run(nb_train(out, "--resume --set optim.max_steps=40 --set checkpoint_every=1000", diverging), log), 1);
  const std::string text = slurp(log);
  EXPECT_TRUE(contains(text, "non-finite loss")) << text;
  EXPECT_TRUE(contains(text, "the last good checkpoint is " + out + "/checkpoint.pt")) << text;
  EXPECT_TRUE(slurp(out + "/checkpoint.pt") == good);

  Restored r(out);
  EXPECT_EQ(r.step, 2);
  {
    torch::NoGradGuard no_grad;
    r.pose->parameters().front().view(-1)[0] = std::numeric_limits<float>::quiet_NaN();
  }
  const std::string error = nb::test::error_message(
      [&] { nb::save_checkpoint(out, r.depth, r.pose, r.adam, {3}, nb::read_checkpoint_config(out)); });
  EXPECT_TRUE(contains(error, "not saving " + out + "/checkpoint.pt at step 3: pose net tensor")) << error;
  EXPECT_TRUE(contains(error, "is not finite")) << error;
  EXPECT_TRUE(slurp(out + "/checkpoint.pt") == good);
  EXPECT_TRUE(temporaries(out).empty());
  fs::remove_all(dir);
}

}  // namespace
