// Export of trained nets as self-contained TorchScript modules (traced from the C++ modules in eval mode)
// that nb_infer (C++) and torch.jit.load (Python) read without this project's training code.
//
// pose_net.pt:  forward(frames [B, 3N, H, W]) -> [B, N(N-1), 6] (tx, ty, tz, rx, ry, rz) per edge in
//               nb::pose_edges(N) order, T_to_from (nb/models/pose_net.h).
// depth_net.pt: forward(image [B, 3, H, W]) -> depth [B, 1, H, W] in metres (the finest scale);
//               describe(image [B, 3, H, W]) -> [B, D] unit place descriptors (nb/models/place_descriptor.h).
// Inputs are RGB in [0, 1] at exactly (H, W) = (height, width); the modules normalise them themselves
// ((x - 0.45) / 0.225). Attributes: height, width, window (int), min_depth, max_depth (float), and
// `metadata`, a JSON string (format, edge order, Euler convention, input normalisation, training config,
// export_id: one random id per export, shared by its files, so that nb_infer refuses files of two exports).
#pragma once
#include <nlohmann/json_fwd.hpp>

#include <string>

#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"

namespace nb {

struct ExportShape {
  int width = 416, height = 128;  // the nets' input size
};

// A fresh export id (16 hex digits).
std::string new_export_id();

// Writes <out_dir>/pose_net.pt and <out_dir>/depth_net.pt (each atomically) with `export_id` in their metadata.
// The nets are traced in eval mode and left in the mode they were in. `training_config`: the resolved config.
void export_models(DepthNet& depth, PoseNet& pose, const ExportShape& shape, const nlohmann::json& training_config,
                   const std::string& export_id, const std::string& out_dir);

}  // namespace nb
