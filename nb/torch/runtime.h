// Process-level libtorch settings: the thread hook for nb::run_app and the run-time device choice.
#pragma once
#include <string>

#include <c10/core/Device.h>

namespace nb {

// Pass as run_app's set_threads: intra-op threads = n, inter-op threads = 1 (the loader has its own).
void set_torch_threads(int n);
// "cpu", "cuda" or "auto" (cuda when available). "cuda" without a GPU: nb::Error naming `key`.
c10::Device select_device(const std::string& name, const std::string& key = "device");
// One line for start-up logs: "cpu (2 threads)" or "cuda:0 (<name>)".
std::string describe_device(const c10::Device& device);

}  // namespace nb
