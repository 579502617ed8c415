#include "nb/torch/runtime.h"

#include <ATen/Parallel.h>
#include <torch/cuda.h>

#include "nb/base/error.h"

namespace nb {

void set_torch_threads(int n) {
  at::set_num_threads(n);
  // Inter-op threads can only be set once per process, before any parallel work.
  static const bool once = [] {
    at::set_num_interop_threads(1);
    return true;
  }();
  (void)once;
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

}  // namespace nb
