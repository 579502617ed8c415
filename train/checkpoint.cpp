#include "train/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <filesystem>
#include <fstream>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"

namespace nb {

std::string checkpoint_path(const std::string& dir) { return (std::filesystem::path(dir) / "checkpoint.pt").string(); }

void save_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam& optimiser,
                     const TrainState& state, const YAML::Node& resolved_config) {
  torch::serialize::OutputArchive root, depth_ar, pose_ar, optim_ar;
  depth->save(depth_ar);
  pose->save(pose_ar);
  optimiser.save(optim_ar);
  root.write("depth_net", depth_ar);
  root.write("pose_net", pose_ar);
  root.write("optimiser", optim_ar);
  root.write("step", torch::tensor(static_cast<int64_t>(state.step)));
  root.write("rng", at::detail::getDefaultCPUGenerator().get_state());
  write_path_atomic(checkpoint_path(dir), [&](const std::string& tmp) { root.save_to(tmp); });
  write_file_atomic((std::filesystem::path(dir) / "config.yaml").string(), [&](std::ostream& os) {
    os << "# resolved nb_train config of the checkpoint beside it (step " << state.step << ")\n"
       << resolved_config << "\n";
  });
}

TrainState load_checkpoint(const std::string& dir, DepthNet& depth, PoseNet& pose, torch::optim::Adam* optimiser) {
  const std::string path = checkpoint_path(dir);
  if (!std::filesystem::exists(path)) fail("checkpoint not found: ", path);
  TrainState state;
  try {
    torch::serialize::InputArchive root, depth_ar, pose_ar, optim_ar;
    root.load_from(path);
    root.read("depth_net", depth_ar);
    root.read("pose_net", pose_ar);
    depth->load(depth_ar);
    pose->load(pose_ar);
    if (optimiser) {
      root.read("optimiser", optim_ar);
      optimiser->load(optim_ar);
    }
    torch::Tensor step, rng;
    root.read("step", step);
    root.read("rng", rng);
    at::Generator generator = at::detail::getDefaultCPUGenerator();
    generator.set_state(rng);
    state.step = step.item<int64_t>();
  } catch (const c10::Error& e) {
    fail("cannot load checkpoint ", path, " (does it match this config's networks?): ", e.what_without_backtrace());
  }
  return state;
}

}  // namespace nb
