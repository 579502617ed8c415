// The exported TorchScript nets (nb_export's pose_net.pt and depth_net.pt) as nb_infer uses them: loaded,
// checked against each other, moved to the device, and wrapped as plain functions.
#pragma once
#include <c10/core/Device.h>
#include <torch/csrc/jit/api/module.h>

#include <functional>
#include <string>

#include "infer/depth_map.h"
#include "infer/export_metadata.h"
#include "nb/models/pose_windows.h"
#include "nb/refine/pose_refinement.h"

namespace nb {

using DescriptorFunction = std::function<torch::Tensor(const torch::Tensor&)>;
constexpr int kDescribeBatch = 16;  // frames per batch of the place descriptor (describe_frames)

// The settings (camera, refinement, photometric term, export id) are the pose file's metadata.
struct ExportedModels : ExportSettings {
  torch::jit::Module pose, depth;
  int width = 0, height = 0, window = 0;  // the input size and window both nets were exported with
  double min_depth = 0, max_depth = 0;
  std::string metadata;  // JSON (train/model_export.h)

  // The depth net's convolutions in bfloat16 on the CPU (nb_infer --depth-precision): ~25 % faster where the
  // CPU has native bfloat16, depth within ~0.4 % (docs/results/refinement.md).
  bool depth_bfloat16 = false;

  PoseFunction pose_function();    // [B, 3N, H, W] -> [B, N(N-1), 6]
  DepthFunction depth_function();  // [B, 3, H, W] -> metres [B, 1, H, W], float32
  // The depth net's place descriptor (learned place recognition): [B, 3, H, W] -> [B, D] unit rows, float32.
  // descriptor_size 0: the export predates it (nb::Error from describe_function, naming the file).
  int descriptor_size = 0;
  std::string depth_path;
  DescriptorFunction describe_function();
  // One forward of each net the run uses on a batch of the size it runs at, in its precision: the first call
  // builds the kernels (oneDNN's, TorchScript's specialisations, ~0.4 s for the depth net in bfloat16), which
  // then belongs to the model load and not to the first frames. Returns the seconds it took.
  // `describe`: the place descriptor too, at kDescribeBatch.
  double warm_up(bool depth_net, bool describe, const c10::Device& device);
};

// Loads <dir>/pose_net.pt and <dir>/depth_net.pt and runs each once on a zero input of its declared size. A
// missing file, a file that is not TorchScript, a module that is not a NeuralBundler export (attributes of the
// wrong type included), a forward that fails or gives the wrong shape (the two files swapped), or two nets of
// different exports, sizes or windows: nb::Error naming the file. The depth file's describe method, where
// it has one, is checked the same way.
ExportedModels load_exported_models(const std::string& dir, const c10::Device& device);

}  // namespace nb
