#include "infer/exported_models.h"

#include <torch/script.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "nb/base/error.h"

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
  const auto meta = nlohmann::json::parse(m.attr("metadata").toStringRef(), nullptr, false);
  if (meta.is_discarded() || !meta.is_object() || !meta.contains("format") || meta["format"] != "neuralbundler-model-1")
    fail(path, ": unknown export format (expected metadata with format neuralbundler-model-1)");
  m.eval();
  return m;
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
  if (m.depth.attr("width").toInt() != m.width || m.depth.attr("height").toInt() != m.height)
    fail(depth_path, ": input size ", m.depth.attr("width").toInt(), "x", m.depth.attr("height").toInt(),
         " differs from ", pose_path, "'s ", m.width, "x", m.height);
  if (m.window < 2) fail(pose_path, ": window ", m.window, " (must be >= 2)");
  return m;
}

PoseFunction ExportedModels::pose_function() {
  return [this](const torch::Tensor& x) { return pose.forward({x}).toTensor(); };
}

DepthFunction ExportedModels::depth_function() {
  return [this](const torch::Tensor& x) { return depth.forward({x}).toTensor(); };
}

}  // namespace nb
