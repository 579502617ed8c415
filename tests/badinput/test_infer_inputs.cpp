// nb_infer and nb_train on bad input (NB_WITH_TORCH): models whose window or size disagree, --frames
// beyond the sequence, bad calibration, unwritable output folders, a malformed NB_CPU_CACHE_MIB, files of two
// exports; all named before any work. The models are stand-ins with the exported attributes and a forward
// that gives the exported nets' shapes: every check comes first.
#include <torch/script.h>

#include <opencv2/imgcodecs.hpp>

#include <filesystem>

#include "badinput/fixtures.h"
#include "support/test_data.h"

namespace nb::test {
namespace {
namespace fs = std::filesystem;

constexpr const char* kMetadata = R"({"format": "neuralbundler-model-1"})";

void save_model(const std::string& path, int64_t width, int64_t height, int64_t window,
                const std::string& metadata = kMetadata) {
  torch::jit::Module m(c10::QualifiedName("__torch__.nbtest.Model"));
  m.register_attribute("height", c10::IntType::get(), height);
  m.register_attribute("width", c10::IntType::get(), width);
  m.register_attribute("window", c10::IntType::get(), window);
  m.register_attribute("min_depth", c10::FloatType::get(), 0.5);
  m.register_attribute("max_depth", c10::FloatType::get(), 80.0);
  m.register_attribute("metadata", c10::StringType::get(), metadata);
  // The shapes the exported nets give: depth [B, 1, H, W], pose [B, N(N-1), 6].
  const bool depth = fs::path(path).filename() == "depth_net.pt";
  m.define(depth ? "def forward(self, x):\n  return x[:, 0:1]\n"
                 : "def forward(self, x):\n  return torch.zeros([x.size(0), " + std::to_string(window * (window - 1)) +
                       ", 6])\n");
  fs::create_directories(fs::path(path).parent_path());
  m.save(path);
}

// A 40-frame dataset and a model folder whose depth net has (depth_width, depth_window).
struct InferCase {
  std::string dir, data, model;
  InferCase(const std::string& name, int64_t depth_width = 64, int64_t depth_window = 3,
            const std::string& calib = kKittiCalib)
      : dir(temp_dir("badinput_" + name)) {
    data = make_dataset(dir, 40, calib);
    model = dir + "/model";
    save_model(model + "/pose_net.pt", 64, 32, 3);
    save_model(model + "/depth_net.pt", depth_width, 32, depth_window);
  }
  CommandResult infer(const std::string& args) const {
    return run_command(app("infer/nb_infer") + " --threads 1 --device cpu --model " + model + " --data " + data +
                       " --seq 00 --out " + dir + "/out " + args);
  }
};

TEST(BadInputInfer, ModelsThatDisagreeAreNamed) {
  const InferCase window("infer_window", 64, 2);
  EXPECT_TRUE(
      exits_with(window.infer(""), 1, "depth_net.pt: window 2 differs from " + window.model + "/pose_net.pt's 3"));
  EXPECT_TRUE(exits_with(InferCase("infer_width", 128).infer(""), 1, "depth_net.pt: input size 128x32 differs from"));
}

// Files of two exports (an nb_export killed between its renames, edge sigmas of the nets it replaced), the two
// nets swapped, or an attribute of the wrong type: named, before any frame is read.
TEST(BadInputInfer, FilesOfAnotherExportAndSwappedNetsAreNamed) {
  const auto meta = [](const std::string& id) {
    return R"({"format": "neuralbundler-model-1", "export_id": ")" + id + "\"}";
  };
  const InferCase c("two_exports");
  save_model(c.model + "/pose_net.pt", 64, 32, 3, meta("aaaa"));
  save_model(c.model + "/depth_net.pt", 64, 32, 3, meta("bbbb"));
  EXPECT_TRUE(exits_with(c.infer(""), 1,
                         c.model + "/depth_net.pt is of export 'bbbb', " + c.model + "/pose_net.pt of export 'aaaa'"));
  save_model(c.model + "/depth_net.pt", 64, 32, 3, meta("aaaa"));
  const std::string sigmas =
      R"({"local": [0.1, 0.1, 0.1, 0.01, 0.01, 0.01], "loop": [1, 1, 1, 0.1, 0.1, 0.1], "export_id": "cccc"})";
  write_text(c.model + "/edge_sigmas.json", sigmas);
  EXPECT_TRUE(exits_with(
      c.infer(""), 1,
      c.model + "/edge_sigmas.json: calibrated the nets of export 'cccc', the folder's nets are of export 'aaaa'"));
  EXPECT_EQ(read_text(c.model + "/edge_sigmas.json"), sigmas);
  fs::remove(c.model + "/edge_sigmas.json");
  fs::copy_file(c.model + "/depth_net.pt", c.model + "/pose_net.pt", fs::copy_options::overwrite_existing);
  EXPECT_TRUE(exits_with(
      c.infer(""), 1, c.model + "/pose_net.pt: forward on a [1, 9, 32, 64] input gives [1, 1, 32, 64], not [1, 6, 6]"));

  const InferCase typed("attribute_type");
  torch::jit::Module m(c10::QualifiedName("__torch__.nbtest.Typed"));
  for (const char* attr : {"height", "width"}) m.register_attribute(attr, c10::IntType::get(), int64_t{32});
  m.register_attribute("window", c10::StringType::get(), std::string("three"));
  for (const char* attr : {"min_depth", "max_depth"}) m.register_attribute(attr, c10::FloatType::get(), 1.0);
  m.register_attribute("metadata", c10::StringType::get(), std::string(kMetadata));
  m.define("def forward(self, x):\n  return x\n");
  m.save(typed.model + "/pose_net.pt");
  EXPECT_TRUE(exits_with(typed.infer(""), 1, typed.model + "/pose_net.pt: attribute 'window' is a String, not an int"));
}

TEST(BadInputInfer, FramesBeyondTheSequenceAreNamed) {
  const InferCase c("infer_frames");
  EXPECT_TRUE(exits_with(c.infer("--frames 1000"), 1,
                         "--frames 1000: sequence " + c.data + "/sequences/00 has only 40 frames"));
  fs::remove(c.data + "/sequences/00/image_2/000017.png");
  EXPECT_TRUE(exits_with(c.infer(""), 1, "image_2/000017.png: image not found (frame 17 of 40)"));
}

// A frame of another size (frame 0 included: it is the reference), a grey frame among colour ones, a 16-bit
// frame: named with its path and the first frame's, before any frame is aligned.
TEST(BadInputInfer, FramesOfAnotherSizeOrFormatAreNamed) {
  const InferCase c("frame_formats");
  const std::string frames = c.data + "/sequences/00/image_2/";
  const auto replace = [&](const std::string& name, const cv::Mat& image) { cv::imwrite(frames + name, image); };
  replace("000017.png", cv::Mat(32, 48, CV_8UC3, cv::Scalar(9, 9, 9)));
  EXPECT_TRUE(exits_with(
      c.infer(""), 1,
      frames + "000017.png: 48x32, 3 channels of 8 bits, but " + frames + "000000.png is 64x32, 3 channels of 8 bits"));
  replace("000017.png", cv::Mat(32, 64, CV_8UC1, cv::Scalar(9)));
  EXPECT_TRUE(exits_with(c.infer(""), 1, frames + "000017.png: 64x32, 1 channel of 8 bits, but "));
  replace("000017.png", cv::Mat(32, 64, CV_16UC3, cv::Scalar(900, 900, 900)));
  EXPECT_TRUE(exits_with(c.infer(""), 1, frames + "000017.png: 64x32, 3 channels of 16 bits, but "));
  replace("000017.png", cv::Mat(32, 64, CV_8UC3, cv::Scalar(9, 9, 9)));
  replace("000000.png", cv::Mat(16, 64, CV_8UC3, cv::Scalar(9, 9, 9)));
  EXPECT_TRUE(exits_with(c.infer(""), 1,
                         frames + "000001.png: 64x32, 3 channels of 8 bits, but " + frames + "000000.png is 64x16"));
  replace("000000.png", cv::Mat(32, 64, CV_16UC3, cv::Scalar(900, 900, 900)));
  EXPECT_TRUE(exits_with(c.infer(""), 1,
                         frames + "000000.png: 64x32, 3 channels of 16 bits (8-bit grey or colour images expected)"));
}

TEST(BadInputInfer, BadCalibrationAndInputFoldersAreNamed) {
  std::string calib = kKittiCalib;
  calib.replace(calib.find("P2: 7.188560000000e+02"), 22, "P2: nan");
  EXPECT_TRUE(
      exits_with(InferCase("infer_calib", 64, 3, calib).infer(""), 1, "calib.txt:3: not a finite number: 'nan'"));
  const InferCase c("infer_folders");
  EXPECT_TRUE(exits_with(c.infer("--vocab " + c.dir), 1, c.dir + ": is a folder, expected a file"));
  EXPECT_TRUE(exits_with(c.infer("--loops-config " + c.dir), 1, c.dir + ": is a folder"));
}

TEST(BadInputInfer, AnUnwritableOutputFolderIsNamedBeforeTheWork) {
  const InferCase c("infer_out");
  write_text(c.dir + "/file", "x");
  const CommandResult r = run_command(app("infer/nb_infer") + " --threads 1 --device cpu --model " + c.model +
                                      " --data " + c.data + " --seq 00 --out " + c.dir + "/file/out");
  EXPECT_TRUE(exits_with(r, 1, "cannot create the folder " + c.dir + "/file/out: " + c.dir + "/file is not a folder"));
}

TEST(BadInputInfer, AMalformedCpuCacheSettingIsNamed) {
  const InferCase c("infer_cache_env");
  for (const std::string value : {"lots", "-1", "99999999999999999999"})
    EXPECT_TRUE(exits_with(
        run_command("NB_CPU_CACHE_MIB=" + value + " " + app("infer/nb_infer") + " --threads 1 --device cpu --model " +
                    c.model + " --data " + c.data + " --seq 00 --out " + c.dir + "/out"),
        1, "NB_CPU_CACHE_MIB: expected a whole number of MiB (0: no cache) from 0 to 1073741824, got '" + value + "'"));
}

// edge_sigmas.json: a folder, sigmas whose information is 0 or overflows, a count that is a string; each
// named with the file before any frame is read.
TEST(BadInputInfer, BadEdgeSigmasAreNamedWithTheFile) {
  const InferCase c("edge_sigmas");
  const std::string path = c.model + "/edge_sigmas.json";
  const auto sigmas = [](const std::string& local, const std::string& extra) {
    return R"({"local": [)" + local + R"(, 0.1, 0.1, 0.01, 0.01, 0.01], "loop": [1, 1, 1, 0.1, 0.1, 0.1])" + extra +
           "}";
  };
  for (const auto& [text, message] : {std::pair{sigmas("1e300", ""), "key 'local' axis 0 is 1e+300"},
                                      {sigmas("1e-200", ""), "key 'local' axis 0 is 1e-200"},
                                      {sigmas("0", ""), "key 'local' axis 0 is 0"},
                                      {sigmas("0.1", R"(, "loop_edges": "many")"), "key 'loop_edges' is \"many\""}}) {
    write_text(path, text);
    EXPECT_TRUE(exits_with(c.infer(""), 1, path + ": " + message));
    EXPECT_EQ(read_text(path), text);
  }
  fs::remove(path);
  fs::create_directories(path);
  EXPECT_TRUE(exits_with(c.infer(""), 1, path + ": not a file"));
}

// The refinement's settings in the export's metadata are checked as the training config's are.
TEST(BadInputInfer, RefinementSettingsOutOfRangeInTheMetadataAreNamed) {
  for (const auto& [refine, message] : {std::pair{R"("iterations": -5)", "refine.iterations is -5"},
                                        {R"("translation_step": -1)", "refine.translation_step is -1"},
                                        {R"("levels": [1e300])", "refine.levels holds 1e+300"}}) {
    const InferCase c("metadata");
    save_model(c.model + "/pose_net.pt", 64, 32, 3,
               std::string(R"({"format": "neuralbundler-model-1", "training_config": {"refine": {)") + refine + "}}}");
    EXPECT_TRUE(exits_with(c.infer(""), 1, message)) << refine;
  }
}

// The images read are those of the training's left camera (the dataset has camera 2 only), or --camera's.
TEST(BadInputInfer, TheCameraComesFromTheExportsTrainingConfig) {
  const InferCase c("left_camera");
  for (const char* model : {"/pose_net.pt", "/depth_net.pt"})
    save_model(c.model + model, 64, 32, 3,
               R"({"format": "neuralbundler-model-1", "training_config": {"data": {"left_camera": 0}}})");
  EXPECT_TRUE(exits_with(c.infer(""), 1, c.data + "/sequences/00/image_0/000000.png: image not found"));
  EXPECT_TRUE(exits_with(c.infer("--camera 1"), 1, c.data + "/sequences/00/image_1/000000.png: image not found"));
}

TEST(BadInputTrain, NanCalibrationIsRefusedOnRead) {
  if (!fs::exists(app("train/nb_train"))) GTEST_SKIP() << "nb_train not built";
  std::string calib = kKittiCalib;
  calib.replace(calib.find("P2: 7.188560000000e+02"), 22, "P2: nan");
  const std::string dir = temp_dir("badinput_train_calib"), data = make_dataset(dir, 40, calib);
  const CommandResult r =
      run_command(app("train/nb_train") + " " + std::string(NB_SOURCE_DIR) +
                  "/configs/tiny.yaml --threads 1 --set data.root=" + data + " --set out_dir=" + dir + "/train");
  EXPECT_TRUE(exits_with(r, 1, "calib.txt:3: not a finite number: 'nan'"));
}

}  // namespace
}  // namespace nb::test
