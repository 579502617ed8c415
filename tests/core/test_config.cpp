// Validated YAML config (unknown keys, wrong types, --set overrides), JSON writer and atomic files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "nb/config/config_reader.h"
#include "nb/io/atomic_file.h"
#include "nb/io/json_writer.h"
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
  EXPECT_NE(nb::test::error_message([&] { read_optim(nb::load_yaml_file(path), path); }).find("b.yaml:3: unknown key 'optim.lrr'"),
            std::string::npos);
  path = write_yaml("c.yaml", "optim:\n  epochs: five\n");
  EXPECT_NE(nb::test::error_message([&] { read_optim(nb::load_yaml_file(path), path); }).find("c.yaml:2: 'optim.epochs' has the wrong type"),
            std::string::npos);
  path = write_yaml("d.yaml", "optim:\n  lr: 0.1\n");
  EXPECT_NE(nb::test::error_message([&] { read_optim(nb::load_yaml_file(path), path); }).find("missing required key 'optim.epochs'"),
            std::string::npos);
  path = write_yaml("e.yaml", "optim: [1, 2\n");
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file(path); }).find("e.yaml:"), std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::load_yaml_file("/nonexistent.yaml"); }).find("config file not found"), std::string::npos);
}

TEST(ConfigReader, SetOverridesExistingKeysOnly) {
  const std::string path = write_yaml("f.yaml", "optim:\n  epochs: 5\n  lr: 0.1\n");
  YAML::Node root = nb::load_yaml_file(path);
  nb::apply_yaml_override(root, "optim.lr=2e-4");
  EXPECT_DOUBLE_EQ(read_optim(root, path).lr, 2e-4);
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(root, "optim.lrr=1"); }).find("unknown key 'lrr'"), std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(root, "optim"); }).find("expects key.path=value"), std::string::npos);
  EXPECT_NE(nb::test::error_message([&] { nb::apply_yaml_override(root, "optim.lr.x=1"); }).find("'lr' is not a mapping"),
            std::string::npos);
}

TEST(ConfigReader, RangeChecksNameTheKeyAndApplyToDefaults) {
  const std::string path = write_yaml("g.yaml", "optim:\n  epochs: 500\n");
  const YAML::Node root = nb::load_yaml_file(path);
  nb::ConfigReader top(root, path);
  nb::ConfigReader r = top.child("optim");
  int epochs = 30;
  EXPECT_NE(nb::test::error_message([&] { r.get("epochs", epochs, 1, 100); }).find("'optim.epochs' = 500 is outside [1, 100]"),
            std::string::npos);
  double lr = -1;  // a bad default is caught too
  EXPECT_NE(nb::test::error_message([&] { r.get("lr", lr, 0.0, 1.0); }).find("'optim.lr' = -1"), std::string::npos);
  int ok = 0;
  EXPECT_EQ(nb::test::error_message([&] { r.get("epochs", ok, 1, 1000); }), "");
  EXPECT_EQ(ok, 500);
}

TEST(JsonWriter, NestedObjectsArraysAndEscapes) {
  std::ostringstream os;
  nb::JsonWriter json(os, false);
  json.begin_object().field("a", 1).field("s", std::string("q\"\n")).key("v").value(std::vector<double>{1.5, 2});
  json.key("o").begin_object().field("nan", std::nan("")).field("b", true).end_object();
  json.key("l").begin_array().value(1).value("x").end_array().end_object();
  EXPECT_EQ(os.str(), R"({"a":1,"s":"q\"\n","v":[1.5,2],"o":{"nan":null,"b":true},"l":[1,"x"]})");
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
