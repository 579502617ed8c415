#include "nb/torch/runtime.h"

#include <ATen/Parallel.h>
#include <torch/cuda.h>

#include <cerrno>
#include <cstdlib>
#include <string>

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
  constexpr long long kDefaultMib = 4096, kMaxMib = 1ll << 30;
  long long mib = kDefaultMib;
  if (const char* v = std::getenv("NB_CPU_CACHE_MIB")) {
    char* end = nullptr;
    errno = 0;
    mib = std::strtoll(v, &end, 10);
    if (end == v || *end != '\0' || errno == ERANGE || mib < 0 || mib > kMaxMib)
      fail("NB_CPU_CACHE_MIB: expected a whole number of MiB from 0 (no cache) to ", kMaxMib, ", got '", v, "'");
  }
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
