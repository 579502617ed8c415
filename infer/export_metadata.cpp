#include "infer/export_metadata.h"

#include <cmath>
#include <tuple>

#include <nlohmann/json.hpp>

#include "nb/base/error.h"

namespace nb {
namespace {

// A value of the training config in the metadata, `fallback` where the export has none (older configs).
template <typename T>
T training_setting(const nlohmann::json& meta, const char* section, const char* key, const T& fallback,
                   const std::string& path) {
  const auto& config = meta.value("training_config", nlohmann::json::object());
  if (!config.is_object() || !config.contains(section) || !config[section].is_object() ||
      !config[section].contains(key))
    return fallback;
  try {
    return config[section][key].get<T>();
  } catch (const nlohmann::json::exception&) {
    fail(path, ": metadata training_config.", section, ".", key, " is ", config[section][key].dump(),
         ", not a value of its type");
  }
}

std::string export_id(const nlohmann::json& meta, const std::string& path) {
  if (!meta.contains("export_id")) return "";
  if (!meta["export_id"].is_string())
    fail(path, ": metadata export_id is ", meta["export_id"].dump(), ", not a string");
  return meta["export_id"].get<std::string>();
}

}  // namespace

ExportSettings read_export_settings(const std::string& metadata, const std::string& path) {
  const auto meta = nlohmann::json::parse(metadata, nullptr, false);
  if (meta.is_discarded() || !meta.is_object()) fail(path, ": metadata is not a JSON object");
  ExportSettings s;
  const double camera = training_setting(meta, "data", "left_camera", 2.0, path);
  if (!(camera >= 0 && camera <= 3 && camera == std::floor(camera)))
    fail(path, ": metadata training_config.data.left_camera is ", camera, " (a camera 0-3)");
  s.left_camera = static_cast<int>(camera);
  const std::string refine_key = path + ": metadata training_config.refine.";
  for (const double level : training_setting(meta, "refine", "levels", std::vector<double>{}, path)) {
    if (!(level >= 0 && level <= RefinementLimits::max_level && level == std::floor(level)))
      fail(refine_key, "levels holds ", level, " (pyramid levels are integers 0-", RefinementLimits::max_level, ")");
    s.refine.levels.push_back(static_cast<int>(level));
  }
  // Exports from before the direct alignment name no method: they get today's default.
  s.refine.method = training_setting(meta, "refine", "method", s.refine.method, path);
  check_refinement_method(s.refine.method, path + ": metadata training_config.refine.method");
  s.refine.brightness = training_setting(meta, "refine", "brightness", s.refine.brightness, path);
  const double iterations =
      training_setting(meta, "refine", "iterations", static_cast<double>(s.refine.iterations), path);
  if (!(iterations >= 0 && iterations <= RefinementLimits::max_iterations && iterations == std::floor(iterations)))
    fail(refine_key, "iterations is ", iterations, " (an integer 0-", RefinementLimits::max_iterations, ")");
  s.refine.iterations = static_cast<int>(iterations);
  s.refine.translation_step = training_setting(meta, "refine", "translation_step", s.refine.translation_step, path);
  s.refine.rotation_step = training_setting(meta, "refine", "rotation_step", s.refine.rotation_step, path);
  // The ranges read_train_config checks: an export is an input like a config.
  for (const auto& [key, v, top] :
       {std::tuple{"translation_step", s.refine.translation_step, RefinementLimits::max_translation_step},
        std::tuple{"rotation_step", s.refine.rotation_step, RefinementLimits::max_rotation_step}})
    if (!(v >= RefinementLimits::min_step && v <= top))
      fail(refine_key, key, " is ", v, " (", RefinementLimits::min_step, "-", top, ")");
  s.photometric.ssim_weight = training_setting(meta, "loss", "ssim_weight", s.photometric.ssim_weight, path);
  s.photometric.min_reprojection =
      training_setting(meta, "loss", "min_reprojection", s.photometric.min_reprojection, path);
  s.photometric.automask = training_setting(meta, "loss", "automask", s.photometric.automask, path);
  if (!(s.photometric.ssim_weight >= 0 && s.photometric.ssim_weight <= 1))
    fail(path, ": metadata training_config.loss.ssim_weight is ", s.photometric.ssim_weight, " (0-1)");
  s.export_id = export_id(meta, path);
  return s;
}

}  // namespace nb
