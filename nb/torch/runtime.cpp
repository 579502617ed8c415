#include "nb/torch/runtime.h"

#include <ATen/Parallel.h>
#include <torch/cuda.h>

#include <string>

#include "nb/base/env_integer.h"
#include "nb/base/error.h"
#include "nb/torch/cpu_block_cache.h"

namespace nb {

void set_torch_threads(int n) {
  at::set_num_threads(n);
  // Inter-op threads can only be set once per process, before any parallel work.
  static const bool once = [] {
    install_cpu_block_cache_from_env();  // first: if it throws, the next call tries both again
    at::set_num_interop_threads(1);
    return true;
  }();
  (void)once;
}

void install_cpu_block_cache_from_env() {
  const long long mib = env_integer("NB_CPU_CACHE_MIB", 4096, 0, 1ll << 30, " of MiB (0: no cache)");
  if (mib > 0) install_cpu_block_cache(static_cast<size_t>(mib) << 20);
}

c10::Device select_device(const std::string& name, const std::string& key) {
  if (name == "cpu") return c10::Device(c10::kCPU);
  if (name == "cuda" || name == "auto") {
    if (torch::cuda::is_available()) return c10::Device(c10::kCUDA, 0);
    if (name == "cuda") fail(key, ": 'cuda' requested but no CUDA device is available (this libtorch: ",
                             torch::cuda::is_available() ? "cuda" : "cpu only", ")");
    return c10::Device(c10::kCPU);
  }
  fail(key, ": expected cpu, cuda or auto, got '", name, "'");
}

std::string describe_device(const c10::Device& device) {
  if (device.is_cpu()) return "cpu (" + std::to_string(at::get_num_threads()) + " threads)";
  return device.str();
}

void to_channels_last(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters())
    if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
}

torch::Tensor conv_input(const torch::Tensor& x, bool channels_last) {
  return x.contiguous(channels_last ? at::MemoryFormat::ChannelsLast : at::MemoryFormat::Contiguous);
}

}  // namespace nb
