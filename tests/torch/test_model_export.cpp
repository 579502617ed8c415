// nb_export's TorchScript modules: loaded back with torch::jit::load (C++) and torch.jit.load (Debian's
// Python), they give the training modules' eval-mode outputs (the place descriptor included) to 1e-5 at batch
// sizes 1 and 2, carry their attributes, and nb_infer's loader refuses files that are not such exports.
#include <gtest/gtest.h>
#include <torch/script.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "infer/exported_models.h"
#include "nb/base/error.h"
#include "nb/models/place_descriptor.h"
#include "support/error_message.h"
#include "support/test_data.h"
#include "train/model_export.h"
#include "train/train_config.h"

namespace {

struct Nets {
  nb::DepthNet depth{nullptr};
  nb::PoseNet pose{nullptr};
};

// Small nets whose batch-norm running statistics are not the initial ones (so eval mode matters).
Nets trained_looking_nets() {
  torch::manual_seed(3);
  nb::DepthNetOptions d;
  d.encoder_depth = 18;
  d.scales = 2;
  d.min_depth = 0.5;
  d.max_depth = 80;
  nb::PoseNetOptions p;
  p.window = 3;
  p.mirror_symmetric = true;
  Nets n{nb::DepthNet(d), nb::PoseNet(p)};
  torch::NoGradGuard no_grad;
  for (int k = 0; k < 3; ++k) n.depth->forward(torch::rand({2, 3, 64, 128}) * 0.8);
  n.depth->train();  // export must switch to eval mode whatever the mode
  return n;
}

void write_raw(const std::string& path, const torch::Tensor& t) {
  const auto c = t.to(torch::kFloat32).contiguous();
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(c.data_ptr<float>()),
             static_cast<std::streamsize>(c.numel() * sizeof(float)));
}

TEST(ModelExport, TorchScriptGivesTheTrainingModulesOutputsInCppAndPython) {
  Nets nets = trained_looking_nets();
  const std::string dir = nb::test::temp_dir("model_export");
  nb::TrainConfig config;
  config.data.width = 128;
  config.data.height = 64;
  config.train_sequences = {"00", "01"};
  const std::string id = nb::new_export_id();
  EXPECT_EQ(id.size(), 16u);
  EXPECT_NE(id, nb::new_export_id());
  nb::export_models(nets.depth, nets.pose, {128, 64}, nb::train_config_to_json(config), id, dir);
  EXPECT_TRUE(nets.depth->is_training()) << "the net's mode is restored";
  EXPECT_EQ(nb::load_exported_models(dir, c10::Device(c10::kCPU)).export_id, id);
  EXPECT_EQ(nb::load_exported_models(dir, c10::Device(c10::kCPU)).descriptor_size, 4 * (256 + 512));

  torch::jit::Module pose = torch::jit::load(dir + "/pose_net.pt"), depth = torch::jit::load(dir + "/depth_net.pt");
  EXPECT_EQ(pose.attr("window").toInt(), 3);
  EXPECT_EQ(depth.attr("width").toInt(), 128);
  EXPECT_EQ(depth.attr("height").toInt(), 64);
  EXPECT_DOUBLE_EQ(depth.attr("min_depth").toDouble(), 0.5);
  EXPECT_DOUBLE_EQ(depth.attr("max_depth").toDouble(), 80.0);
  const auto metadata = nlohmann::json::parse(pose.attr("metadata").toStringRef());
  EXPECT_EQ(metadata.at("format"), "neuralbundler-model-1");
  EXPECT_EQ(metadata.at("export_id"), id);
  EXPECT_EQ(metadata.at("edge_order"), nlohmann::json::parse("[[0,1],[0,2],[1,0],[1,2],[2,0],[2,1]]"));
  EXPECT_EQ(metadata.at("training_config").at("data").at("width"), 128);
  // Sequence names keep their type: "00", not 0 (the Python check below reads them too).
  EXPECT_EQ(metadata.at("training_config").at("data").at("train_sequences"), nlohmann::json::parse(R"(["00", "01"])"));

  nets.depth->eval();
  nets.pose->eval();
  torch::NoGradGuard no_grad;
  for (int64_t B : {1, 2}) {
    const auto frames = torch::rand({B, 9, 64, 128});
    const auto image = frames.slice(1, 0, 3).contiguous();
    const auto pose_ref = nets.pose->forward(frames);
    const auto depth_ref = nb::disp_to_depth(nets.depth->forward(image).front(), 0.5, 80);
    const auto pose_out = pose.forward({frames}).toTensor();
    const auto depth_out = depth.forward({image}).toTensor();
    ASSERT_EQ(pose_out.sizes(), (std::vector<int64_t>{B, 6, 6}));
    ASSERT_EQ(depth_out.sizes(), (std::vector<int64_t>{B, 1, 64, 128}));
    EXPECT_LT((pose_out - pose_ref).abs().max().item<double>(), 1e-5) << "batch " << B;
    EXPECT_LT(((depth_out - depth_ref).abs() / depth_ref).max().item<double>(), 1e-5) << "batch " << B;
    // The place descriptor (describe): 4 strips x (256 + 512) channels of ResNet-18, as the C++ module's.
    const auto describe_out = depth.get_method("describe")({image}).toTensor();
    ASSERT_EQ(describe_out.sizes(), (std::vector<int64_t>{B, 4 * (256 + 512)}));
    EXPECT_LT((describe_out - nb::place_descriptor(nets.depth->encode(image))).abs().max().item<double>(), 1e-5);
    // The same through Python: inputs and expected outputs as raw float32 files.
    const std::string cases = dir + "/b" + std::to_string(B);
    std::filesystem::create_directories(cases);
    write_raw(cases + "/frames.f32", frames);
    write_raw(cases + "/pose.f32", pose_ref);
    write_raw(cases + "/depth.f32", depth_ref);
    const auto script = std::filesystem::path(__FILE__).parent_path().parent_path() / "python" / "export_roundtrip.py";
    const std::string cmd = "/usr/bin/python3 " + script.string() + " --model " + dir + " --cases " + cases +
                            " --batch " + std::to_string(B);
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
}

TEST(ModelExport, InferLoaderRefusesMissingAndForeignFiles) {
  const std::string dir = nb::test::temp_dir("model_export_bad");
  try {
    nb::load_exported_models(dir, c10::Device(c10::kCPU));
    FAIL() << "no error";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("pose_net.pt: exported model not found"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/pose_net.pt") << "not a model";
  std::ofstream(dir + "/depth_net.pt") << "not a model";
  try {
    nb::load_exported_models(dir, c10::Device(c10::kCPU));
    FAIL() << "no error";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("pose_net.pt: not a TorchScript file"), std::string::npos) << e.what();
  }
  torch::jit::Module foreign("__torch__.Foreign");
  foreign.register_parameter("w", torch::ones({1}), false);
  foreign.define("def forward(self, x):\n  return x * self.w\n");
  foreign.save(dir + "/pose_net.pt");
  try {
    nb::load_exported_models(dir, c10::Device(c10::kCPU));
    FAIL() << "no error";
  } catch (const nb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a NeuralBundler export (no attribute 'height')"), std::string::npos)
        << e.what();
  }
  // Every attribute there, but metadata that is not JSON, or another format's.
  for (const std::string metadata : {"not json {", R"({"format": "neuralbundler-model-0"})", R"(["format"])"}) {
    torch::jit::Module other("__torch__.Other");
    other.define("def forward(self, x):\n  return x\n");
    for (const char* attr : {"height", "width", "window"})
      other.register_attribute(attr, c10::IntType::get(), int64_t{64});
    for (const char* attr : {"min_depth", "max_depth"}) other.register_attribute(attr, c10::FloatType::get(), 1.0);
    other.register_attribute("metadata", c10::StringType::get(), metadata);
    other.save(dir + "/pose_net.pt");
    try {
      nb::load_exported_models(dir, c10::Device(c10::kCPU));
      ADD_FAILURE() << "no error for metadata " << metadata;
    } catch (const nb::Error& e) {
      EXPECT_NE(std::string(e.what()).find("pose_net.pt: unknown export format"), std::string::npos) << e.what();
    }
  }
}

// The test-time pose refinement nb_infer applies by default is the training config's `refine` section, read
// from the export's metadata with the photometric term's form; exports without one refine nothing.
TEST(ModelExport, InferLoaderReadsTheTrainingConfigsRefinement) {
  const std::string dir = nb::test::temp_dir("model_export_refine");
  const auto save = [&](const std::string& training_config) {
    for (const char* file : {"pose_net.pt", "depth_net.pt"}) {
      torch::jit::Module m("__torch__.Stand");
      m.define(std::string(file) == "depth_net.pt"
                   ? "def forward(self, x):\n  return x[:, 0:1]\n"
                   : "def forward(self, x):\n  return torch.zeros([x.size(0), 6, 6])\n");
      for (const char* attr : {"height", "width"}) m.register_attribute(attr, c10::IntType::get(), int64_t{64});
      m.register_attribute("window", c10::IntType::get(), int64_t{3});
      for (const char* attr : {"min_depth", "max_depth"}) m.register_attribute(attr, c10::FloatType::get(), 1.0);
      const std::string metadata = R"({"format": "neuralbundler-model-1")" +
                                   (training_config.empty() ? "" : R"(, "training_config": )" + training_config) + "}";
      m.register_attribute("metadata", c10::StringType::get(), metadata);
      m.save(dir + "/" + file);
    }
    return nb::load_exported_models(dir, c10::Device(c10::kCPU));
  };
  EXPECT_FALSE(save("").refine.enabled());
  EXPECT_FALSE(save(R"({"loss": {"ssim_weight": 0.5}})").refine.enabled());
  const nb::ExportedModels m = save(R"({"refine": {"levels": [2, 0], "iterations": 7, "translation_step": 0.05,
      "rotation_step": 0.002}, "loss": {"ssim_weight": 0.5, "automask": true, "min_reprojection": true}})");
  EXPECT_EQ(m.refine.levels, (std::vector<int>{2, 0}));
  EXPECT_EQ(m.refine.iterations, 7);
  EXPECT_DOUBLE_EQ(m.refine.translation_step, 0.05);
  EXPECT_DOUBLE_EQ(m.refine.rotation_step, 0.002);
  EXPECT_DOUBLE_EQ(m.photometric.ssim_weight, 0.5);
  EXPECT_TRUE(m.photometric.automask);
  EXPECT_TRUE(m.photometric.min_reprojection);
  const std::string error = nb::test::error_message([&] { save(R"({"refine": {"levels": "2 0"}})"); });
  EXPECT_NE(error.find("pose_net.pt: metadata training_config.refine.levels is \"2 0\""), std::string::npos) << error;
}

}  // namespace
