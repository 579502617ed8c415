// The settings an export carries in its metadata JSON (nb_export: the training config and the export id)
// that nb_infer follows: the camera, the test-time refinement and the photometric term it minimises.
#pragma once
#include <string>

#include "nb/losses/window_loss.h"
#include "nb/refine/pose_refinement_options.h"

namespace nb {

struct ExportSettings {
  int left_camera = 2;            // the camera the nets were trained on (data.left_camera; 2 if unnamed)
  std::string export_id;          // "" for exports older than the id
  PoseRefinementOptions refine;   // the training config's `refine` section (off in exports without one)
  WindowLossOptions photometric;  // `loss.ssim_weight`, `min_reprojection`, `automask`
};

// Reads `metadata` (JSON) of the export file `path`: a value of the wrong type or out of the training
// config's range is an nb::Error naming the file and key; keys an older export lacks keep their defaults.
ExportSettings read_export_settings(const std::string& metadata, const std::string& path);

}  // namespace nb
