#include "infer/exported_models.h"

#include <torch/script.h>

#include <cmath>
#include <filesystem>
#include <tuple>

#include <nlohmann/json.hpp>

#include "nb/base/error.h"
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
  if (!m.attr("metadata").isString()) fail(path, ": attribute 'metadata' is a ", m.attr("metadata").tagKind(), ", not a string");
  const auto meta = nlohmann::json::parse(m.attr("metadata").toStringRef(), nullptr, false);
  if (meta.is_discarded() || !meta.is_object() || !meta.contains("format") || meta["format"] != "neuralbundler-model-1")
    fail(path, ": unknown export format (expected metadata with format neuralbundler-model-1)");
  m.eval();
  return m;
}

// A value of the training config in the metadata, `fallback` where the export has none (older configs).
template <typename T>
T training_setting(const nlohmann::json& meta, const char* section, const char* key, const T& fallback,
                   const std::string& path) {
  const auto& config = meta.value("training_config", nlohmann::json::object());
  if (!config.is_object() || !config.contains(section) || !config[section].is_object() || !config[section].contains(key))
    return fallback;
  try {
    return config[section][key].get<T>();
  } catch (const nlohmann::json::exception&) {
    fail(path, ": metadata training_config.", section, ".", key, " is ", config[section][key].dump(),
         ", not a value of its type");
  }
}

// One forward on zeros of the declared input size: a module that cannot run on it (a wrong size attribute,
// the other net's file) fails here, naming the file, and not after all the frames.
void check_forward(torch::jit::Module& m, const std::string& path, const c10::Device& device, int64_t channels,
                   const std::vector<int64_t>& expected) {
  const int64_t H = m.attr("height").toInt(), W = m.attr("width").toInt();
  if (H <= 0 || W <= 0 || H > 4096 || W > 4096) fail(path, ": input size ", W, "x", H, " (1-4096 a side)");
  torch::Tensor y;
  try {
    torch::NoGradGuard no_grad;
    const auto out = m.forward({torch::zeros({1, channels, H, W}, torch::TensorOptions().device(device))});
    if (!out.isTensor()) fail(path, ": forward gives a ", out.tagKind(), ", not a tensor");
    y = out.toTensor();
  } catch (const c10::Error& e) {
    fail(path, ": forward on a [1, ", channels, ", ", H, ", ", W, "] input fails (", std::string(e.what_without_backtrace()).substr(0, 200),
         "); is this the export's own file?");
  }
  if (y.sizes() != c10::IntArrayRef(expected))
    fail(path, ": forward on a [1, ", channels, ", ", H, ", ", W, "] input gives ", y.sizes(), ", not ", c10::IntArrayRef(expected),
         "; is this the export's own file?");
}

std::string export_id(const nlohmann::json& meta, const std::string& path) {
  if (!meta.contains("export_id")) return "";
  if (!meta["export_id"].is_string()) fail(path, ": metadata export_id is ", meta["export_id"].dump(), ", not a string");
  return meta["export_id"].get<std::string>();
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
  const auto meta = nlohmann::json::parse(m.metadata);
  const double camera = training_setting(meta, "data", "left_camera", 2.0, pose_path);
  if (!(camera >= 0 && camera <= 3 && camera == std::floor(camera)))
    fail(pose_path, ": metadata training_config.data.left_camera is ", camera, " (a camera 0-3)");
  m.left_camera = static_cast<int>(camera);
  const std::string refine_key = pose_path + ": metadata training_config.refine.";
  for (const double level : training_setting(meta, "refine", "levels", std::vector<double>{}, pose_path)) {
    if (!(level >= 0 && level <= RefinementLimits::max_level && level == std::floor(level)))
      fail(refine_key, "levels holds ", level, " (pyramid levels are integers 0-", RefinementLimits::max_level, ")");
    m.refine.levels.push_back(static_cast<int>(level));
  }
  // Exports from before the direct alignment name no method: they get today's default.
  m.refine.method = training_setting(meta, "refine", "method", m.refine.method, pose_path);
  check_refinement_method(m.refine.method, pose_path + ": metadata training_config.refine.method");
  m.refine.brightness = training_setting(meta, "refine", "brightness", m.refine.brightness, pose_path);
  const double iterations = training_setting(meta, "refine", "iterations", static_cast<double>(m.refine.iterations), pose_path);
  if (!(iterations >= 0 && iterations <= RefinementLimits::max_iterations && iterations == std::floor(iterations)))
    fail(refine_key, "iterations is ", iterations, " (an integer 0-", RefinementLimits::max_iterations, ")");
  m.refine.iterations = static_cast<int>(iterations);
  m.refine.translation_step = training_setting(meta, "refine", "translation_step", m.refine.translation_step, pose_path);
  m.refine.rotation_step = training_setting(meta, "refine", "rotation_step", m.refine.rotation_step, pose_path);
  // The ranges read_train_config checks: an export is an input like a config.
  for (const auto& [key, v, top] : {std::tuple{"translation_step", m.refine.translation_step, RefinementLimits::max_translation_step},
                                    std::tuple{"rotation_step", m.refine.rotation_step, RefinementLimits::max_rotation_step}})
    if (!(v >= RefinementLimits::min_step && v <= top)) fail(refine_key, key, " is ", v, " (", RefinementLimits::min_step, "-", top, ")");
  m.photometric.ssim_weight = training_setting(meta, "loss", "ssim_weight", m.photometric.ssim_weight, pose_path);
  m.photometric.min_reprojection = training_setting(meta, "loss", "min_reprojection", m.photometric.min_reprojection, pose_path);
  m.photometric.automask = training_setting(meta, "loss", "automask", m.photometric.automask, pose_path);
  if (m.depth.attr("width").toInt() != m.width || m.depth.attr("height").toInt() != m.height)
    fail(depth_path, ": input size ", m.depth.attr("width").toInt(), "x", m.depth.attr("height").toInt(),
         " differs from ", pose_path, "'s ", m.width, "x", m.height);
  if (m.window < 2 || m.window > 16) fail(pose_path, ": window ", m.window, " (2-16)");
  m.export_id = export_id(meta, pose_path);
  const std::string depth_id = export_id(nlohmann::json::parse(m.depth.attr("metadata").toStringRef()), depth_path);
  if (depth_id != m.export_id)
    fail(depth_path, " is of export '", depth_id, "', ", pose_path, " of export '", m.export_id,
         "': the two files come from different exports (an nb_export that did not finish?); export again");
  check_forward(m.pose, pose_path, device, 3 * m.window, {1, m.window * (m.window - 1), 6});
  check_forward(m.depth, depth_path, device, 3, {1, 1, m.height, m.width});
  return m;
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

}  // namespace nb
