// Process-level libtorch settings: the thread hook for nb::run_app and the run-time device choice.
#pragma once
#include <string>

#include <c10/core/Device.h>
#include <torch/nn/module.h>

namespace nb {

// Pass as run_app's set_threads: intra-op threads = n, inter-op threads = 1 (the loader has its own);
// the first call also installs the CPU block cache (install_cpu_block_cache_from_env).
void set_torch_threads(int n);
// The CPU block cache (cpu_block_cache.h) with an idle limit of NB_CPU_CACHE_MIB MiB (default 4096;
// 0: not installed, glibc malloc alone). A malformed value: nb::Error naming the variable.
void install_cpu_block_cache_from_env();
// "cpu", "cuda" or "auto" (cuda when available). "cuda" without a GPU: nb::Error naming `key`.
c10::Device select_device(const std::string& name, const std::string& key = "device");
// One line for start-up logs: "cpu (2 threads)" or "cuda:0 (<name>)".
std::string describe_device(const c10::Device& device);

// While alive and `enabled`: CPU ops autocast to bfloat16 (convolutions in bfloat16, results in float32 where
// autocast keeps them), as torch.autocast("cpu") does; the cast cache is cleared at the end.
class CpuBfloat16Autocast {
 public:
  explicit CpuBfloat16Autocast(bool enabled);
  ~CpuBfloat16Autocast();
  CpuBfloat16Autocast(const CpuBfloat16Autocast&) = delete;
  CpuBfloat16Autocast& operator=(const CpuBfloat16Autocast&) = delete;

 private:
  bool enabled_, was_enabled_ = false;
  c10::ScalarType was_dtype_ = c10::kBFloat16;
};
// Whether this CPU computes bfloat16 dot products natively (AVX512-BF16 or AMX-BF16 in /proc/cpuinfo); elsewhere
// bfloat16 is emulated and slower than float32.
bool cpu_has_native_bfloat16();

// Convolution weights (4-D parameters) of `module` in channels-last (NHWC) memory format, where oneDNN's
// and cuDNN's convolutions run without reordering; values and shapes are unchanged.
void to_channels_last(torch::nn::Module& module);
// `x` in channels-last format when `channels_last`, otherwise contiguous (NCHW).
torch::Tensor conv_input(const torch::Tensor& x, bool channels_last);

}  // namespace nb
