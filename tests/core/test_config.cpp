// Validated YAML config (unknown keys, wrong types, NaN, repeated keys, base files, --set overrides),
// the metrics' JSON (non-finite figures as null) and atomic files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "nb/config/config_reader.h"
#include "nb/eval/metrics_report.h"
#include "nb/io/atomic_file.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace {

std::string write_yaml(const std::string& name, const std::string& text) {
  const std::string path = nb::test::temp_dir("config") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

struct Optim {
  double lr = 1e-4;
  int epochs = 30;
};

Optim read_optim(const YAML::Node& root, const std::string& file) {
  nb::ConfigReader top(root, file);
  Optim o;
  nb::ConfigReader r = top.child("optim");
  r.get("lr", o.lr);
  r.require("epochs", o.epochs);
  r.finish();
  top.finish();
  return o;
}

TEST(ConfigReader, ReadsValuesAndKeepsDefaults) {
  const std::string path = write_yaml("a.yaml", "optim:\n  epochs: 5\n");
  const Optim o = read_optim(nb::load_yaml_file(path), path);
  EXPECT_EQ(o.epochs, 5);
  EXPECT_DOUBLE_EQ(o.lr, 1e-4);
}

TEST(ConfigReader, UnknownKeyWrongTypeAndMissingKeyAreErrors) {
  std::string path = write_yaml("b.yaml", "optim:\n  epochs: 5\n  lrr: 0.1\n");
  EXPECT_NE(nb::test::error_message([&] {
              read_optim(nb::load_yaml_file(path), path);
            }).find("b.yaml:3: unknown key 'optim.lrr'"),
            std::string::npos);
  path = write_yaml("c.yaml", "optim:\n  epochs: five\n");
  EXPECT_NE(nb::test::error_message([&] {
              read_optim(nb::load_yaml_file(path), path);
            }).find("c.yaml:2: 'optim.epochs' has the wrong type"),
            std::string::npos);
  path = write_yaml("d.yaml", "optim:\n  lr: 0.1\n");
  EXPECT_NE(nb::test::error_message([&] {
              read_optim(nb::load_yaml_file(path), path);
            }).find("missing required key 'optim.epochs'"),
            std::string::npos);
  path = write_yaml("e.yaml", "optim: [1, 2\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(path); }).find("e.yaml:"), std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file("/nonexistent.yaml"); }).find("config file not found"),
            std::string::npos);
}

TEST(ConfigReader, SetOverridesExistingKeysOnly) {
  const std::string path = write_yaml("f.yaml", "optim:\n  epochs: 5\n  lr: 0.1\n");
  YAML::Node root = nb::load_yaml_file(path);
  nb::apply_yaml_override(root, "optim.lr=2e-4");
  EXPECT_DOUBLE_EQ(read_optim(root, path).lr, 2e-4);
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(root, "optim.lrr=1"); }).find("unknown key 'lrr'"),
            std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(root, "optim"); }).find("expects key.path=value"),
            std::string::npos);
  EXPECT_NE(
      nb::test::error_message([&] { nb::apply_yaml_override(root, "optim.lr.x=1"); }).find("'lr' is not a mapping"),
      std::string::npos);
}

TEST(ConfigReader, RangeChecksNameTheKeyAndApplyToDefaults) {
  const std::string path = write_yaml("g.yaml", "optim:\n  epochs: 500\n");
  const YAML::Node root = nb::load_yaml_file(path);
  nb::ConfigReader top(root, path);
  nb::ConfigReader r = top.child("optim");
  int epochs = 30;
  EXPECT_NE(nb::test::error_message([&] {
              r.get("epochs", epochs, 1, 100);
            }).find("'optim.epochs' = 500 is outside [1, 100]"),
            std::string::npos);
  double lr = -1;  // a bad default is caught too
  EXPECT_NE(nb::test::error_message([&] { r.get("lr", lr, 0.0, 1.0); }).find("'optim.lr' = -1"), std::string::npos);
  int ok = 0;
  EXPECT_EQ(nb::test::error_message([&] { r.get("epochs", ok, 1, 1000); }), "");
  EXPECT_EQ(ok, 500);
}

// Files written into one fresh folder (write_yaml's folder is emptied on every call).
struct YamlFolder {
  std::string dir = nb::test::temp_dir("config_base");
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = dir + "/" + name;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::ofstream(path) << text;
    return path;
  }
};

TEST(ConfigReader, BaseChainsMergeMappingsAndTheFileWins) {
  const YamlFolder f;
  // top.yaml -> sub/mid.yaml -> sub/root.yaml: each base path relative to the file naming it.
  f.write("sub/root.yaml", "optim:\n  lr: 0.1\n  epochs: 3\n  betas: [0.9, 0.99]\nseed: 7\ndevice: cpu\n");
  f.write("sub/mid.yaml", "base: root.yaml\noptim:\n  epochs: 4\nseed: 8\n");
  const std::string top =
      f.write("top.yaml", "# a preset\nbase: sub/mid.yaml\noptim:\n  lr: 0.2\n  betas: [0.5]\nout: x\n");
  const YAML::Node root = nb::load_yaml_file(top);
  EXPECT_FALSE(root["base"]) << "'base' is resolved, not a setting";
  EXPECT_DOUBLE_EQ(root["optim"]["lr"].as<double>(), 0.2);                                // the file's own
  EXPECT_EQ(root["optim"]["epochs"].as<int>(), 4);                                        // the nearer base's
  EXPECT_EQ(root["optim"]["betas"].as<std::vector<double>>(), std::vector<double>{0.5});  // a list is replaced
  EXPECT_EQ(root["seed"].as<int>(), 8);
  EXPECT_EQ(root["device"].as<std::string>(), "cpu");  // the farthest base's
  EXPECT_EQ(root["out"].as<std::string>(), "x");
  EXPECT_EQ(root.size(), 4u);  // optim, seed, device, out
  EXPECT_EQ(root["optim"].size(), 3u);

  // The file's own keys keep their lines; inherited ones have none (their lines are another file's).
  const std::string typo = f.write("typo.yaml", "base: sub/root.yaml\noptim:\n  lrr: 1\n");
  EXPECT_NE(nb::test::error_message([&] {
              read_optim(nb::load_yaml_file(typo), typo);
            }).find("typo.yaml:3: unknown key 'optim.lrr'"),
            std::string::npos);
  f.write("sub/bad.yaml", "optim:\n  epochs: five\n");
  const std::string inherits = f.write("inherits.yaml", "base: sub/bad.yaml\n");
  EXPECT_NE(nb::test::error_message([&] {
              read_optim(nb::load_yaml_file(inherits), inherits);
            }).find("inherits.yaml: 'optim.epochs' has the wrong type"),
            std::string::npos);
  // An empty mapping in the file keeps the base's ("key:" with no value keeps the default).
  f.write("plain.yaml", "optim:\n  epochs: 3\n");
  const std::string empty_section = f.write("empty_section.yaml", "base: plain.yaml\noptim:\n");
  EXPECT_EQ(read_optim(nb::load_yaml_file(empty_section), empty_section).epochs, 3);
}

TEST(ConfigReader, MissingOrCyclicBaseNamesTheFile) {
  const YamlFolder f;
  const std::string missing = f.write("missing.yaml", "seed: 1\nbase: nowhere.yaml\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(missing); }).find("missing.yaml:2: base file not found: "),
            std::string::npos);
  f.write("a.yaml", "base: b.yaml\n");
  const std::string b = f.write("b.yaml", "base: a.yaml\nseed: 1\n");
  const std::string cycle = nb::test::error_message([&] { nb::load_yaml_file(b); });
  EXPECT_NE(cycle.find("a.yaml:1: base cycle: "), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("b.yaml -> "), std::string::npos) << cycle;
  const std::string self = f.write("self.yaml", "base: ./self.yaml\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(self); }).find("self.yaml:1: base cycle"),
            std::string::npos);
  const std::string not_a_name = f.write("list.yaml", "base: [a.yaml]\n");
  EXPECT_NE(nb::test::error_message([&] {
              nb::load_yaml_file(not_a_name);
            }).find("list.yaml:1: 'base' must name a YAML file"),
            std::string::npos);
}

TEST(ConfigReader, RepeatedKeysAreErrorsNamingKeyAndLine) {
  std::string path = write_yaml("dup.yaml", "optim:\n  lr: 0.1\n  epochs: 3\n  lr: 0.2\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(path); }).find("dup.yaml:4: duplicate key 'optim.lr'"),
            std::string::npos);
  path = write_yaml("dup_top.yaml", "seed: 1\noptim: {lr: 1}\nseed: 2\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(path); }).find("dup_top.yaml:3: duplicate key 'seed'"),
            std::string::npos);
  path = write_yaml("dup_list.yaml", "windows:\n  - {a: 1, a: 2}\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(path); }).find("duplicate key 'windows.a'"),
            std::string::npos);
  path = write_yaml("same_name.yaml", "a: {x: 1}\nb: {x: 2}\n");  // one name in two mappings is fine
  EXPECT_EQ(nb::test::error_message([&] { nb::load_yaml_file(path); }), "");
  YAML::Node root = nb::load_yaml_file(path);
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(root, "a={y: 1, y: 2}"); }).find("duplicate key 'y'"),
            std::string::npos);
}

TEST(ConfigReader, NanAndInfAreRejectedNamingTheKey) {
  for (const char* value : {".nan", ".NaN", ".inf", "-.inf"}) {
    const std::string path = write_yaml("nan.yaml", std::string("optim:\n  epochs: 5\n  lr: ") + value + "\n");
    EXPECT_NE(nb::test::error_message([&] {
                read_optim(nb::load_yaml_file(path), path);
              }).find("nan.yaml:3: 'optim.lr' must be finite"),
              std::string::npos)
        << value;
  }
  const std::string path = write_yaml("nan_list.yaml", "ends: [0.5, .nan]\n");
  nb::ConfigReader top(nb::load_yaml_file(path), path);
  std::vector<double> ends;
  EXPECT_NE(nb::test::error_message([&] { top.get("ends", ends); }).find("'ends' must be finite"), std::string::npos);
  // Range checks catch NaN and inf however they arise (comparisons with NaN are all false).
  EXPECT_NE(nb::test::error_message([&] {
              nb::check_range(top, "lr", std::nan(""), 0.0, 1.0);
            }).find("'lr' = nan is outside"),
            std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::check_range(top, "lr", HUGE_VAL, 0.0, HUGE_VAL); }).find("'lr' = inf"),
            std::string::npos);
  EXPECT_EQ(nb::test::error_message([&] { nb::check_range(top, "lr", 1.0, 0.0, 1.0); }), "");
}

TEST(ConfigReader, SetOnAnEmptyFileNamesTheKey) {
  const std::string path = write_yaml("empty.yaml", "");
  YAML::Node root = nb::load_yaml_file(path);
  EXPECT_NE(nb::test::error_message([&] {
              nb::apply_yaml_override(root, "optim.lr=1");
            }).find("--set optim.lr: unknown key 'optim' (the config is empty)"),
            std::string::npos);
  YAML::Node list = YAML::Load("[1, 2]");
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(list, "a=1"); }).find("the config is not a mapping"),
            std::string::npos);
  // A wrong --set value is named by key, without the line 1 of the value's own text.
  root = nb::load_yaml_file(write_yaml("set.yaml", "\n\noptim:\n  epochs: 5\n"));
  nb::apply_yaml_override(root, "optim.epochs=five");
  EXPECT_NE(nb::test::error_message([&] {
              read_optim(root, "set.yaml");
            }).find("set.yaml: 'optim.epochs' has the wrong type"),
            std::string::npos);
}

TEST(MetricsJson, NonFiniteFiguresAreWrittenAsNullInOrder) {
  nb::OdometryMetrics m;
  const double inf = std::numeric_limits<double>::infinity();
  m.t_err_pct = std::nan("");
  m.ate_m = inf;
  m.rpe_trans_m = -inf;
  m.scale = 1.25;
  m.t_err_by_length_pct = {1.5, std::nan("")};
  const auto j = nlohmann::ordered_json::parse(nb::metrics_json(m).dump(2));  // parse fails on NaN / Infinity text
  EXPECT_EQ(j.begin().key(), "t_err_pct");
  EXPECT_TRUE(j.at("t_err_pct").is_null());
  EXPECT_TRUE(j.at("ate_m").is_null());
  EXPECT_TRUE(j.at("rpe_trans_m").is_null());
  EXPECT_EQ(j.at("t_err_by_length_pct"), nlohmann::ordered_json::parse("[1.5, null]"));
  EXPECT_EQ(j.at("scale").get<double>(), 1.25);
  EXPECT_EQ(j.at("align"), "none");
  EXPECT_FALSE(j.contains("rpe_delta_m"));  // only when evo's RPE was computed
}

TEST(AtomicFile, FailedWriteLeavesTargetUntouched) {
  const std::string dir = nb::test::temp_dir("atomic");
  const std::string target = dir + "/out.txt";
  nb::write_file_atomic(target, [](std::ostream& os) { os << "old\n"; });
  EXPECT_THROW(nb::write_file_atomic(target,
                                     [](std::ostream& os) {
                                       os << "partial";
                                       throw nb::Error("interrupted");
                                     }),
               nb::Error);
  std::ifstream in(target);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);
}

}  // namespace
