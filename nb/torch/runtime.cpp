#include "nb/torch/runtime.h"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>
#include <torch/cuda.h>
#include <torch/version.h>

#include <fstream>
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

namespace {
// libtorch 2.4 made the autocast state per device type; the CPU-only calls before it are deprecated since.
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 4)
bool cpu_autocast_enabled() { return at::autocast::is_autocast_enabled(at::kCPU); }
void set_cpu_autocast(bool on) { at::autocast::set_autocast_enabled(at::kCPU, on); }
c10::ScalarType cpu_autocast_dtype() { return at::autocast::get_autocast_dtype(at::kCPU); }
void set_cpu_autocast_dtype(c10::ScalarType t) { at::autocast::set_autocast_dtype(at::kCPU, t); }
#else
bool cpu_autocast_enabled() { return at::autocast::is_cpu_enabled(); }
void set_cpu_autocast(bool on) { at::autocast::set_cpu_enabled(on); }
c10::ScalarType cpu_autocast_dtype() { return at::autocast::get_autocast_cpu_dtype(); }
void set_cpu_autocast_dtype(c10::ScalarType t) { at::autocast::set_autocast_cpu_dtype(t); }
#endif
}  // namespace

CpuBfloat16Autocast::CpuBfloat16Autocast(bool enabled) : enabled_(enabled) {
  if (!enabled_) return;
  was_enabled_ = cpu_autocast_enabled();
  was_dtype_ = cpu_autocast_dtype();
  set_cpu_autocast(true);
  set_cpu_autocast_dtype(c10::kBFloat16);
  at::autocast::increment_nesting();
}

CpuBfloat16Autocast::~CpuBfloat16Autocast() {
  if (!enabled_) return;
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  set_cpu_autocast(was_enabled_);
  set_cpu_autocast_dtype(was_dtype_);
}

bool cpu_has_native_bfloat16() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("flags", 0) == 0)
      return line.find(" avx512_bf16") != std::string::npos || line.find(" amx_bf16") != std::string::npos;
  return false;
}

void install_cpu_block_cache_from_env() {
  const long long mib = env_integer("NB_CPU_CACHE_MIB", 4096, 0, 1ll << 30, " of MiB (0: no cache)");
  if (mib > 0) install_cpu_block_cache(static_cast<size_t>(mib) << 20);
}

c10::Device select_device(const std::string& name, const std::string& key) {
  if (name == "cpu") return c10::Device(c10::kCPU);
  if (name == "cuda" || name == "auto") {
    if (torch::cuda::is_available()) return c10::Device(c10::kCUDA, 0);
    if (name == "cuda")
      fail(key, ": 'cuda' requested but no CUDA device is available (this libtorch: ",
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
