// nb_train's settings (train/train_config.h): the KITTI presets resolved through their base file, and
// values the reader rejects naming the key instead of passing them on to libtorch.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "nb/config/config_reader.h"
#include "support/error_message.h"
#include "train/train_config.h"

namespace {

std::string preset_path(const std::string& name) {
  const std::string here = __FILE__;
  return here.substr(0, here.rfind("/tests/")) + "/configs/" + name;
}
nb::TrainConfig read_preset(const std::string& name) {
  const std::string path = preset_path(name);
  return nb::read_train_config(nb::load_yaml_file(path), path);
}
std::string resolved(const nb::TrainConfig& c) { return YAML::Dump(nb::train_config_to_yaml(c)); }

TEST(TrainConfig, KittiPresetsResolveAsTheirFullCopiesDid) {
  // A sample of the paper's settings, as the full copies of kitti.yaml wrote them out.
  const nb::TrainConfig kitti = read_preset("kitti.yaml");
  EXPECT_EQ(kitti.data.root, "data/kitti");
  EXPECT_EQ(kitti.train_sequences, (std::vector<std::string>{"00", "01", "02", "03", "04", "05", "06", "07", "08"}));
  EXPECT_EQ(kitti.val_sequences, (std::vector<std::string>{"09", "10"}));
  EXPECT_EQ(kitti.data.width, 416);
  EXPECT_EQ(kitti.data.height, 128);
  EXPECT_EQ(kitti.data.window, 3);
  EXPECT_EQ(kitti.depth.encoder_depth, 50);
  EXPECT_EQ(kitti.depth.scales, 4);
  EXPECT_EQ(kitti.loader.batch_size, 4);
  EXPECT_DOUBLE_EQ(kitti.lr, 1e-4);
  EXPECT_DOUBLE_EQ(kitti.lr_halve_every, 0.2);
  EXPECT_EQ(kitti.epochs, 30);
  EXPECT_DOUBLE_EQ(kitti.loss.stereo, 1.0);
  EXPECT_DOUBLE_EQ(kitti.loss.cycle, 0.1);
  EXPECT_EQ(kitti.out_dir, "runs/kitti");
  EXPECT_EQ(kitti.checkpoint_every, 1000);
  EXPECT_EQ(kitti.log_every, 20);

  // The copies were kitti.yaml with these keys changed and nothing else.
  const auto expect_kitti_with = [&](const std::string& name, const std::vector<std::string>& changes) {
    YAML::Node root = nb::load_yaml_file(preset_path("kitti.yaml"));
    for (const std::string& c : changes) nb::apply_yaml_override(root, c);
    EXPECT_EQ(resolved(read_preset(name)), resolved(nb::read_train_config(root, "kitti.yaml"))) << name;
  };
  expect_kitti_with("kitti_mono.yaml", {"loss.stereo=0.0", "loss.cycle=0.0", "out_dir=runs/kitti_mono"});
  expect_kitti_with("kitti_nocycle.yaml", {"loss.cycle=0.0", "out_dir=runs/kitti_nocycle"});
  const nb::TrainConfig mono = read_preset("kitti_mono.yaml"), nocycle = read_preset("kitti_nocycle.yaml");
  EXPECT_DOUBLE_EQ(mono.loss.stereo, 0.0);
  EXPECT_DOUBLE_EQ(mono.loss.cycle, 0.0);
  EXPECT_EQ(mono.out_dir, "runs/kitti_mono");
  EXPECT_DOUBLE_EQ(nocycle.loss.stereo, 1.0);
  EXPECT_DOUBLE_EQ(nocycle.loss.cycle, 0.0);
  EXPECT_EQ(nocycle.out_dir, "runs/kitti_nocycle");
  EXPECT_EQ(nocycle.depth.encoder_depth, 50);
  EXPECT_EQ(mono.val_sequences, kitti.val_sequences);
}

// --set changes only a key its file names (a typo is refused): the presets users start from name every
// setting the config has, so each can be set from the command line.
TEST(TrainConfig, UserPresetsNameEverySetting) {
  for (const std::string name : {"kitti.yaml", "kitti_mono.yaml", "kitti_nocycle.yaml", "synth.yaml"}) {
    const YAML::Node file = nb::load_yaml_file(preset_path(name));
    std::vector<std::string> missing;
    const std::function<void(const YAML::Node&, const YAML::Node&, const std::string&)> walk =
        [&](const YAML::Node& all, const YAML::Node& named, const std::string& prefix) {
          for (const auto& kv : all) {
            const std::string key = kv.first.as<std::string>();
            if (!named.IsMap() || !named[key])
              missing.push_back(prefix + key);
            else if (kv.second.IsMap())
              walk(kv.second, named[key], prefix + key + ".");
          }
        };
    walk(nb::train_config_to_yaml(read_preset(name)), file, "");
    EXPECT_TRUE(missing.empty()) << name << " does not name " << ::testing::PrintToString(missing);
  }
  // The keys kitti.yaml gained keep the paper's method: consecutive frames forward, every term from
  // the start, the last step kept.
  const nb::TrainConfig kitti = read_preset("kitti.yaml");
  EXPECT_EQ(kitti.data.strides, (std::vector<int>{1}));
  EXPECT_DOUBLE_EQ(kitti.temporal_starts, 0.0);
  EXPECT_TRUE(kitti.select_sequences.empty());
  EXPECT_FALSE(kitti.refine.enabled());  // the paper's inference: the pose net alone
  const nb::TrainConfig synth = read_preset("synth.yaml");
  EXPECT_EQ(synth.refine.levels, (std::vector<int>{2, 0}));
  EXPECT_EQ(synth.refine.method, "direct");
  EXPECT_TRUE(synth.refine.brightness);
}

// The message of reading a small valid config with section.key set to `value` (YAML text).
std::string error_with(const std::string& section, const std::string& key, const std::string& value) {
  YAML::Node root = YAML::Load(R"(
data: {root: /nonexistent, train_sequences: ["00"], width: 128, height: 64}
model: {encoder_depth: 18, scales: 2}
optim: {lr: 1.0e-3, epochs: 1}
)");
  (section.empty() ? root[key] : root[section][key]) = YAML::Load(value);
  return nb::test::error_message([&] { nb::read_train_config(root, "tiny.yaml"); });
}

TEST(TrainConfig, NanInfAndNegativeCountsAreRejectedNamingTheKey) {
  EXPECT_NE(error_with("optim", "lr", ".nan").find("'optim.lr' must be finite"), std::string::npos);
  EXPECT_NE(error_with("optim", "lr", ".inf").find("'optim.lr' must be finite"), std::string::npos);
  EXPECT_NE(error_with("optim", "beta2", ".nan").find("'optim.beta2' must be finite"), std::string::npos);
  EXPECT_NE(error_with("optim", "beta1", "1.0").find("'optim.beta1' = 1.0"), std::string::npos);
  EXPECT_NE(error_with("loss", "stereo", "-.inf").find("'loss.stereo' must be finite"), std::string::npos);
  EXPECT_NE(error_with("loss", "cycle", "-0.1").find("'loss.cycle' = -0.1"), std::string::npos);
  EXPECT_NE(error_with("loss", "coarse_to_fine_ends", "[.nan]").find("'loss.coarse_to_fine_ends' must be finite"),
            std::string::npos);
  EXPECT_NE(error_with("optim", "max_steps", "-1").find("'optim.max_steps' = -1 is outside"), std::string::npos);
  EXPECT_NE(error_with("", "validate_every", "-5").find("'validate_every' = -5 is outside"), std::string::npos);
  EXPECT_NE(error_with("", "max_minutes", "-0.5").find("'max_minutes' = -0.5"), std::string::npos);
  EXPECT_NE(error_with("", "threads", "-1").find("'threads' = -1"), std::string::npos);
  EXPECT_NE(error_with("data", "depth_eval_frames", "-1").find("'data.depth_eval_frames' = -1"), std::string::npos);
  EXPECT_NE(error_with("data", "val_max_frames", "-2").find("'data.val_max_frames' = -2"), std::string::npos);
  EXPECT_NE(error_with("data", "strides", "[1, 0]").find("'data.strides' = 0"), std::string::npos);
  EXPECT_NE(error_with("data", "strides", "[]").find("'data.strides' must list"), std::string::npos);
  EXPECT_NE(error_with("refine", "levels", "[2, -1]").find("'refine.levels' = -1"), std::string::npos);
  EXPECT_NE(error_with("refine", "method", "gauss").find("'refine.method' = 'gauss' (must be direct or adam)"),
            std::string::npos);
  EXPECT_NE(error_with("refine", "iterations", "-3").find("'refine.iterations' = -3"), std::string::npos);
  EXPECT_NE(error_with("refine", "translation_step", "0").find("'refine.translation_step' = 0"), std::string::npos);
  EXPECT_NE(error_with("refine", "rotation_step", ".nan").find("'refine.rotation_step' must be finite"),
            std::string::npos);
  // 0 means "off" or "all" for these, and stays valid.
  for (const auto& [section, key] : std::vector<std::pair<std::string, std::string>>{{"optim", "max_steps"},
                                                                                     {"", "validate_every"},
                                                                                     {"", "max_minutes"},
                                                                                     {"data", "depth_eval_frames"},
                                                                                     {"loss", "cycle"}})
    EXPECT_EQ(error_with(section, key, "0"), "") << section << "." << key;
}

// Removed settings: an older config or checkpoint that carries them at false (then their default) reads as
// before; true is refused naming the key.
TEST(TrainConfig, RemovedSettingsReadAtTheirOldDefaultAndAreRefusedOn) {
  for (const auto& [section, key] :
       std::vector<std::pair<std::string, std::string>>{{"data", "reverse"}, {"model", "pose_coordinates"}}) {
    EXPECT_EQ(error_with(section, key, "false"), "") << key;
    EXPECT_NE(error_with(section, key, "true").find("'" + section + "." + key + "' ("), std::string::npos) << key;
    EXPECT_NE(error_with(section, key, "true").find("was removed"), std::string::npos) << key;
  }
}

// data.select_sequences: a route listed twice, or also held out or trained on, is refused naming both keys.
TEST(TrainConfig, SelectionSplitApartFromTheOthers) {
  EXPECT_EQ(error_with("data", "select_sequences", "[\"05\", \"06\"]"), "");
  EXPECT_NE(error_with("data", "select_sequences", "[\"05\", \"05\"]").find("lists '05' twice"), std::string::npos);
  EXPECT_NE(error_with("data", "select_sequences", "[\"00\"]")
                .find("'data.select_sequences' and 'data.train_sequences' both list '00'"),
            std::string::npos);
  YAML::Node root = YAML::Load(R"(
data: {root: /nonexistent, train_sequences: ["00"], val_sequences: ["10"], select_sequences: ["10"], width: 128, height: 64}
)");
  EXPECT_NE(nb::test::error_message([&] {
              nb::read_train_config(root, "tiny.yaml");
            }).find("'data.select_sequences' and 'data.val_sequences' both list '10'"),
            std::string::npos);
}

}  // namespace

// docs/settings.md is nb_train --help-settings' output: regenerate it (build/train/nb_train --help-settings >
// docs/settings.md) when a setting changes. Every key the config writes is in it, with its help and a range
// where the reader checks one.
TEST(TrainConfig, SettingsReferenceIsDocsSettingsMd) {
  std::ifstream in(preset_path("../docs/settings.md"));
  ASSERT_TRUE(in) << "docs/settings.md is missing";
  const std::string docs((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(docs, nb::settings_markdown())
      << "docs/settings.md is out of date: build/train/nb_train --help-settings > docs/settings.md";
  const auto reference = nb::settings_reference();
  const YAML::Node written = nb::train_config_to_yaml(nb::TrainConfig{});
  size_t keys = 0;
  for (const auto& top : written) keys += top.second.IsMap() ? top.second.size() : 1;
  EXPECT_EQ(reference.size(), keys);
  for (const nb::SettingDoc& d : reference) {
    EXPECT_FALSE(d.help.empty()) << d.key;
    EXPECT_EQ(d.help.find('|'), std::string::npos) << d.key << ": a '|' breaks the table";
  }
  const auto window =
      std::find_if(reference.begin(), reference.end(), [](const auto& d) { return d.key == "data.window"; });
  ASSERT_NE(window, reference.end());
  EXPECT_EQ(window->range, "2 to 10");
  EXPECT_EQ(window->default_value, "3");
  EXPECT_EQ(window->type, "integer");
  EXPECT_NE(error_with("data", "window", "11").find("'data.window' = 11 is outside [2, 10]"), std::string::npos);
}
