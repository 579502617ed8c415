#include "train/model_export.h"

#include <torch/csrc/jit/api/module.h>
#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/csrc/jit/serialization/export.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "nb/base/error.h"
#include "nb/geometry/window_edges.h"
#include "nb/io/atomic_file.h"
#include "nb/io/sink_file.h"
#include "nb/models/eval_mode.h"
#include "nb/models/place_descriptor.h"

namespace nb {
namespace {

// A TorchScript module whose parameters and buffers are the C++ module's own tensors (names with '.'
// replaced by '_'), so that tracing a method records them as attributes rather than constants.
torch::jit::Module module_of(const std::string& name, torch::nn::Module& net) {
  torch::jit::Module m(c10::QualifiedName("__torch__.nb." + name));
  const auto flat = [](std::string key) {
    std::replace(key.begin(), key.end(), '.', '_');
    return key;
  };
  for (const auto& p : net.named_parameters()) m.register_parameter(flat(p.key()), p.value(), false);
  for (const auto& b : net.named_buffers()) m.register_buffer(flat(b.key()), b.value());
  return m;
}

// Adds method `method` to m: `fn` traced on `example`.
void add_traced_method(torch::jit::Module& m, const std::string& method, const torch::Tensor& example,
                       const std::function<torch::Tensor(const torch::Tensor&)>& fn) {
  torch::NoGradGuard no_grad;
  const auto traced = torch::jit::tracer::trace(
      {example}, [&](torch::jit::Stack in) -> torch::jit::Stack { return {fn(in.at(0).toTensor())}; },
      [](const torch::autograd::Variable&) { return std::string(); }, /*strict=*/true, /*force_outplace=*/false, &m);
  auto* function = m._ivalue()->compilation_unit()->create_function(c10::QualifiedName(*m.type()->name(), method),
                                                                    traced.first->graph);
  m.type()->addMethod(function);
}

void add_attributes(torch::jit::Module& m, const ExportShape& shape, int window, const DepthNetOptions& depth,
                    const std::string& metadata) {
  m.register_attribute("height", c10::IntType::get(), int64_t{shape.height});
  m.register_attribute("width", c10::IntType::get(), int64_t{shape.width});
  m.register_attribute("window", c10::IntType::get(), int64_t{window});
  m.register_attribute("min_depth", c10::FloatType::get(), depth.min_depth);
  m.register_attribute("max_depth", c10::FloatType::get(), depth.max_depth);
  m.register_attribute("metadata", c10::StringType::get(), metadata);
}

}  // namespace

std::string new_export_id() {
  std::random_device device;
  std::mt19937_64 rng((static_cast<uint64_t>(device()) << 32) ^ device() ^
                      static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  char id[17];
  std::snprintf(id, sizeof(id), "%016llx", static_cast<unsigned long long>(rng()));
  return id;
}

void export_models(DepthNet& depth, PoseNet& pose, const ExportShape& shape, const nlohmann::json& training_config,
                   const std::string& export_id, const std::string& out_dir) {
  if (shape.width % 32 != 0 || shape.height % 32 != 0)
    fail("export: the input size must be a multiple of 32, got ", shape.width, "x", shape.height);
  const int N = pose->options().window;
  nlohmann::json meta;
  meta["format"] = "neuralbundler-model-1";
  meta["export_id"] = export_id;
  meta["edge_order"] = nlohmann::json::array();
  for (const auto& [from, to] : pose_edges(N)) meta["edge_order"].push_back({from, to});
  meta["edge_transform"] = "T_to_from: points of view `from` into view `to`, [tx, ty, tz, rx, ry, rz]";
  meta["euler"] = "R = Rx(rx) Ry(ry) Rz(rz), radians";
  meta["input"] =
      "RGB in [0, 1], [B, 3, H, W] (depth) or the N frames on channels [B, 3N, H, W] (pose); "
      "normalised inside as (x - 0.45) / 0.225";
  meta["depth_output"] = "metres, [B, 1, H, W], finest scale";
  meta["describe_output"] = "global place descriptor, [B, D], unit rows (depth_net.pt's describe method)";
  meta["training_config"] = training_config;
  const std::string metadata = meta.dump();

  EvalMode depth_eval(*depth), pose_eval(*pose);
  const auto device = depth->parameters().front().device();
  torch::jit::Module pose_module = module_of("PoseNet", *pose);
  add_traced_method(pose_module, "forward", torch::rand({1, 3 * N, shape.height, shape.width}, device),
                    [&](const torch::Tensor& x) { return pose->forward(x); });
  const auto& o = depth->options();
  const torch::Tensor image = torch::rand({1, 3, shape.height, shape.width}, device);
  torch::jit::Module depth_module = module_of("DepthNet", *depth);
  add_traced_method(depth_module, "forward", image, [&](const torch::Tensor& x) {
    return disp_to_depth(depth->forward(x).front(), o.min_depth, o.max_depth);
  });
  add_traced_method(depth_module, "describe", image,
                    [&](const torch::Tensor& x) { return place_descriptor(depth->encode(x)); });
  for (auto* m : {&pose_module, &depth_module}) add_attributes(*m, shape, N, o, metadata);
  const std::filesystem::path dir(out_dir);
  // Through a sink: Module::save(file) aborts the process on a full disk.
  for (const auto& [name, module] :
       {std::pair{"pose_net.pt", &pose_module}, std::pair{"depth_net.pt", &depth_module}}) {
    const std::string path = (dir / name).string();
    write_path_atomic(path, [&](const std::string& tmp) {
      try {
        write_through_sink(tmp, path, [&](const ByteSink& sink) { torch::jit::ExportModule(*module, sink); });
      } catch (const c10::Error& e) {
        fail("cannot write ", path, ": ", e.what_without_backtrace());
      }
    });
  }
}

}  // namespace nb
