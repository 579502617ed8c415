#include "infer/exported_models.h"

#include <torch/script.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <tuple>

#include <nlohmann/json.hpp>

#include "nb/base/error.h"
#include "nb/base/seconds_since.h"
#include "nb/torch/runtime.h"

namespace nb {
namespace {

torch::jit::Module load_module(const std::string& path, const c10::Device& device) {
  if (!std::filesystem::is_regular_file(path)) fail(path, ": exported model not found (write it with nb_export)");
  torch::jit::Module m;
  try {
    m = torch::jit::load(path, device);
  } catch (const c10::Error& e) {
    fail(path, ": not a TorchScript file (", std::string(e.what_without_backtrace()).substr(0, 200), ")");
  }
  for (const char* attr : {"height", "width", "window", "min_depth", "max_depth", "metadata"})
    if (!m.hasattr(attr)) fail(path, ": not a NeuralBundler export (no attribute '", attr, "')");
  for (const char* attr : {"height", "width", "window"})
    if (!m.attr(attr).isInt()) fail(path, ": attribute '", attr, "' is a ", m.attr(attr).tagKind(), ", not an int");
  for (const char* attr : {"min_depth", "max_depth"})
    if (!m.attr(attr).isDouble()) fail(path, ": attribute '", attr, "' is a ", m.attr(attr).tagKind(), ", not a float");
  if (!m.attr("metadata").isString())
    fail(path, ": attribute 'metadata' is a ", m.attr("metadata").tagKind(), ", not a string");
  const auto meta = nlohmann::json::parse(m.attr("metadata").toStringRef(), nullptr, false);
  if (meta.is_discarded() || !meta.is_object() || !meta.contains("format") || meta["format"] != "neuralbundler-model-1")
    fail(path, ": unknown export format (expected metadata with format neuralbundler-model-1)");
  m.eval();
  return m;
}

// One forward on zeros of the declared input size: a module that cannot run on it (a wrong size attribute,
// the other net's file) fails here, naming the file, and not after all the frames.
// Returns the output's sizes; `expected` -1 entries match any size.
std::vector<int64_t> check_method(torch::jit::Module& m, const std::string& method, const std::string& path,
                                  const c10::Device& device, int64_t channels, const std::vector<int64_t>& expected) {
  const int64_t H = m.attr("height").toInt(), W = m.attr("width").toInt();
  if (H <= 0 || W <= 0 || H > 4096 || W > 4096) fail(path, ": input size ", W, "x", H, " (1-4096 a side)");
  torch::Tensor y;
  try {
    torch::NoGradGuard no_grad;
    const auto out = m.get_method(method)({torch::zeros({1, channels, H, W}, torch::TensorOptions().device(device))});
    if (!out.isTensor()) fail(path, ": ", method, " gives a ", out.tagKind(), ", not a tensor");
    y = out.toTensor();
  } catch (const c10::Error& e) {
    fail(path, ": ", method, " on a [1, ", channels, ", ", H, ", ", W, "] input fails (",
         std::string(e.what_without_backtrace()).substr(0, 200), "); is this the export's own file?");
  }
  bool matches = y.dim() == static_cast<int64_t>(expected.size());
  for (size_t i = 0; matches && i < expected.size(); ++i) matches = expected[i] < 0 || y.size(i) == expected[i];
  if (!matches)
    fail(path, ": ", method, " on a [1, ", channels, ", ", H, ", ", W, "] input gives ", y.sizes(), ", not ",
         c10::IntArrayRef(expected), "; is this the export's own file?");
  return y.sizes().vec();
}

}  // namespace

ExportedModels load_exported_models(const std::string& dir, const c10::Device& device) {
  const std::string pose_path = (std::filesystem::path(dir) / "pose_net.pt").string();
  const std::string depth_path = (std::filesystem::path(dir) / "depth_net.pt").string();
  ExportedModels m;
  m.pose = load_module(pose_path, device);
  m.depth = load_module(depth_path, device);
  m.width = static_cast<int>(m.pose.attr("width").toInt());
  m.height = static_cast<int>(m.pose.attr("height").toInt());
  m.window = static_cast<int>(m.pose.attr("window").toInt());
  m.min_depth = m.depth.attr("min_depth").toDouble();
  m.max_depth = m.depth.attr("max_depth").toDouble();
  m.metadata = m.pose.attr("metadata").toStringRef();
  static_cast<ExportSettings&>(m) = read_export_settings(m.metadata, pose_path);
  if (m.depth.attr("width").toInt() != m.width || m.depth.attr("height").toInt() != m.height)
    fail(depth_path, ": input size ", m.depth.attr("width").toInt(), "x", m.depth.attr("height").toInt(),
         " differs from ", pose_path, "'s ", m.width, "x", m.height);
  if (m.window < 2 || m.window > 16) fail(pose_path, ": window ", m.window, " (2-16)");
  const std::string depth_id = read_export_settings(m.depth.attr("metadata").toStringRef(), depth_path).export_id;
  if (depth_id != m.export_id)
    fail(depth_path, " is of export '", depth_id, "', ", pose_path, " of export '", m.export_id,
         "': the two files come from different exports (an nb_export that did not finish?); export again");
  check_method(m.pose, "forward", pose_path, device, 3 * m.window, {1, m.window * (m.window - 1), 6});
  check_method(m.depth, "forward", depth_path, device, 3, {1, 1, m.height, m.width});
  m.depth_path = depth_path;
  if (m.depth.find_method("describe"))
    m.descriptor_size = static_cast<int>(check_method(m.depth, "describe", depth_path, device, 3, {1, -1})[1]);
  return m;
}

double ExportedModels::warm_up(bool depth_net, bool describe, const c10::Device& device) {
  const auto start = std::chrono::steady_clock::now();
  torch::NoGradGuard no_grad;
  const auto zeros = [&](int64_t batch, int64_t channels) {
    return torch::zeros({batch, channels, height, width}, torch::TensorOptions().device(device));
  };
  // Twice: TorchScript's profiling executor records shapes on the first call and optimises on the second.
  for (int k = 0; k < 2; ++k) {
    pose_function()(zeros(kPoseBatch, 3 * window));
    if (depth_net) depth_function()(zeros(kDepthBatch, 3));
    if (describe) describe_function()(zeros(kDescribeBatch, 3));
  }
  return seconds_since(start);
}

PoseFunction ExportedModels::pose_function() {
  return [this](const torch::Tensor& x) { return pose.forward({x}).toTensor(); };
}

DepthFunction ExportedModels::depth_function() {
  return [this](const torch::Tensor& x) {
    const CpuBfloat16Autocast autocast(depth_bfloat16 && x.is_cpu());
    return depth.forward({x}).toTensor().to(torch::kFloat32);
  };
}

DescriptorFunction ExportedModels::describe_function() {
  if (descriptor_size <= 0)
    fail(depth_path,
         ": the export has no place descriptor (describe method; exports before it had none): "
         "export again with nb_export to use --loops learned");
  return [this](const torch::Tensor& x) {
    const CpuBfloat16Autocast autocast(depth_bfloat16 && x.is_cpu());
    return depth.get_method("describe")({x}).toTensor().to(torch::kFloat32);
  };
}

}  // namespace nb
