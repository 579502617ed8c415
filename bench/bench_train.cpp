// Training-step throughput of nb_train's step (depth net + pose net + window objective + Adam) on random
// windows, against the same step in the PyTorch Python reference (bench/bench_train_reference.py) run by
// Debian's /usr/bin/python3 in the same run. Prints a table: s/step, it/s, images/s, ratio, peak memory.
// --profile adds where the C++ step spends its time: each forward, the objective, the backward through the
// objective and through the nets (split at the nets' outputs), and Adam.
#include <torch/autograd.h>
#include <torch/cuda.h>
#include <torch/optim/adam.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/losses/window_loss.h"
#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"
#include "nb/torch/cpu_block_cache.h"
#include "nb/torch/runtime.h"

namespace {

double peak_rss_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

// Value of "key": number in a one-line JSON object.
double json_number(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\":");
  if (at == std::string::npos) nb::fail("reference output lacks '", key, "': ", json);
  return std::stod(json.substr(at + key.size() + 3));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("Training-step throughput: C++ (libtorch) vs the PyTorch Python reference");
  int width = 416, height = 128, batch = 4, window = 3, encoder = 50, scales = 4, steps = 5, warmup = 1;
  std::string device_name = "cpu", python = "/usr/bin/python3";
  bool no_python = false, profile = false, channels_last = false;
  cli.add_option("--width", width);
  cli.add_option("--height", height);
  cli.add_option("--batch", batch);
  cli.add_option("--window", window);
  cli.add_option("--encoder", encoder, "ResNet depth 18, 34, 50");
  cli.add_option("--scales", scales);
  cli.add_option("--steps", steps, "Timed steps");
  cli.add_option("--warmup", warmup, "Untimed steps first");
  cli.add_option("--device", device_name, "cpu, cuda or auto (the Python reference always runs on the CPU)");
  cli.add_option("--python", python, "Interpreter with torch for the reference");
  cli.add_flag("--no-python", no_python, "Skip the Python reference");
  cli.add_flag("--profile", profile, "Time the phases of the C++ step");
  cli.add_flag("--channels-last", channels_last, "Nets' weights and inputs in channels-last memory format");
  return nb::run_app(
      cli, argc, argv,
      [&] {
        const auto device = nb::select_device(device_name, "--device");
        torch::manual_seed(0);
        nb::DepthNetOptions dopt;
        dopt.encoder_depth = encoder;
        dopt.scales = scales;
        nb::PoseNetOptions popt;
        popt.window = window;
        nb::DepthNet depth(dopt);
        nb::PoseNet pose(popt);
        depth->to(device);
        pose->to(device);
        if (channels_last) {
          nb::to_channels_last(*depth);
          nb::to_channels_last(*pose);
        }
        auto params = depth->parameters();
        for (const auto& p : pose->parameters()) params.push_back(p);
        int64_t n_params = 0;
        for (const auto& p : params) n_params += p.numel();
        torch::optim::Adam adam(params, torch::optim::AdamOptions(1e-4));
        const auto opts = torch::TensorOptions().device(device);
        nb::WindowBatch b;
        b.frames = torch::rand({batch, window, 3, height, width}, opts);
        b.right = torch::rand({batch, 3, height, width}, opts);
        b.K = torch::tensor({0.58 * width, 0.0, 0.5 * width, 0.0, 1.92 * height, 0.5 * height, 0.0, 0.0, 1.0}, opts)
                  .view({1, 3, 3})
                  .repeat({batch, 1, 1});
        b.K_inv = torch::linalg_inv(b.K);
        b.T_right_left = torch::eye(4, opts).repeat({batch, 1, 1});
        b.T_right_left.select(1, 0).select(1, 3).fill_(-0.54);
        nb::WindowLossOptions lopt;
        const auto depth_input = nb::conv_input(b.frames.view({batch * window, 3, height, width}), channels_last);
        const auto pose_input = nb::conv_input(b.frames.view({batch, window * 3, height, width}), channels_last);
        // Phase timer: synchronises a CUDA device so each phase is its own work, not its launch.
        auto now = [&] {
          if (device.is_cuda()) torch::cuda::synchronize();
          return std::chrono::steady_clock::now();
        };
        const char* phase_names[] = {"depth net forward",  "pose net forward", "objective forward",
                                     "objective backward", "nets backward",    "Adam step"};
        constexpr int kPhases = 6;
        std::vector<std::vector<double>> phases(kPhases);
        std::vector<double> times;
        for (int it = 0; it < warmup + steps; ++it) {
          std::vector<std::chrono::steady_clock::time_point> t{now()};
          auto disps = depth->forward(depth_input);
          if (profile) t.push_back(now());
          auto poses = pose->forward(pose_input);
          if (profile) t.push_back(now());
          adam.zero_grad();
          if (profile) {
            // The objective on leaf copies of the nets' outputs, so its backward stops there; the nets'
            // backward then takes the copies' gradients: together the same work as one backward.
            std::vector<torch::Tensor> outputs = disps, leaves;
            outputs.push_back(poses);
            for (const auto& o : outputs) leaves.push_back(o.detach().requires_grad_());
            const std::vector<torch::Tensor> leaf_disps(leaves.begin(), leaves.end() - 1);
            auto loss = nb::window_loss(b, leaf_disps, leaves.back(), lopt);
            t.push_back(now());
            loss.total.backward();
            t.push_back(now());
            std::vector<torch::Tensor> grads;
            for (const auto& l : leaves) grads.push_back(l.grad().defined() ? l.grad() : torch::zeros_like(l));
            torch::autograd::backward(outputs, grads);
            t.push_back(now());
          } else {
            auto loss = nb::window_loss(b, disps, poses, lopt);
            loss.total.backward();
          }
          adam.step();
          t.push_back(now());
          if (it < warmup) continue;
          times.push_back(std::chrono::duration<double>(t.back() - t.front()).count());
          if (profile)
            for (int p = 0; p < kPhases; ++p)
              phases[p].push_back(std::chrono::duration<double>(t[p + 1] - t[p]).count());
        }
        auto median = [](std::vector<double> v) {
          std::sort(v.begin(), v.end());
          return v[v.size() / 2];
        };
        const double cpp_s = median(times);
        const double cpp_peak = peak_rss_mib();

        double py_s = 0, py_peak = 0, py_params = 0;
        if (!no_python) {
          const auto script = std::filesystem::path(NB_SOURCE_DIR) / "bench" / "bench_train_reference.py";
          std::ostringstream cmd;
          cmd << python << ' ' << script.string() << " --width " << width << " --height " << height << " --batch "
              << batch << " --window " << window << " --encoder " << encoder << " --scales " << scales << " --steps "
              << steps << " --warmup " << warmup << " --threads " << nb::app_threads();
          FILE* pipe = popen(cmd.str().c_str(), "r");
          if (!pipe) nb::fail("cannot run ", cmd.str());
          std::string out;
          char buf[512];
          while (fgets(buf, sizeof buf, pipe)) out += buf;
          if (pclose(pipe) != 0) nb::fail("reference failed: ", cmd.str(), "\n", out);
          py_s = json_number(out, "step_s_median");
          py_peak = json_number(out, "peak_rss_mib");
          py_params = json_number(out, "params");
        }
        const int images = batch * (window + 1);  // N left frames + the right image per window
        std::printf(
            "training step: ResNet-%d, %dx%d, batch %d, N = %d, %d scales, %s, %d threads, median of %d steps\n",
            encoder, width, height, batch, window, scales, nb::describe_device(device).c_str(), nb::app_threads(),
            steps);
        std::printf("| implementation | s/step | it/s | images/s | peak RSS (MiB) | parameters |\n");
        std::printf("|---|---|---|---|---|---|\n");
        std::printf("| C++ libtorch%s | %.3f | %.3f | %.2f | %.0f | %lld |\n",
                    channels_last ? " (channels-last)"
                    : profile     ? " (profiled step)"
                                  : "",
                    cpp_s, 1 / cpp_s, images / cpp_s, cpp_peak, static_cast<long long>(n_params));
        if (!no_python) {
          std::printf("| PyTorch Python (CPU) | %.3f | %.3f | %.2f | %.0f | %.0f |\n", py_s, 1 / py_s, images / py_s,
                      py_peak, py_params);
          std::printf("speed ratio C++ / Python (it/s): %.2f\n", py_s / cpp_s);
        }
        if (nb::cpu_block_cache_installed()) {
          const auto c = nb::cpu_block_cache_stats();
          std::printf(
              "CPU block cache (NB_CPU_CACHE_MIB): %zu MiB in large blocks, %zu MiB idle, %zu hits, %zu misses\n",
              c.large_bytes >> 20, c.cached_bytes >> 20, c.hits, c.misses);
        } else {
          std::printf("CPU block cache off (NB_CPU_CACHE_MIB=0): glibc malloc\n");
        }
        if (profile) {
          double sum = 0;
          for (const auto& p : phases) sum += median(p);
          std::printf("\n| C++ step phase | s (median) | share |\n|---|---|---|\n");
          for (int p = 0; p < kPhases; ++p)
            std::printf("| %s | %.3f | %.0f %% |\n", phase_names[p], median(phases[p]), 100 * median(phases[p]) / sum);
        }
        return 0;
      },
      nb::set_torch_threads);
}
