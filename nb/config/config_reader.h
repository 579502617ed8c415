// Validated YAML configuration: typed reads with defaults, errors that name the file, line and key
// path, and unknown keys rejected. Modules describe their settings as a struct plus a read() function.
#pragma once
#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

#include "nb/app/error.h"

namespace nb {

// Loads a YAML file; syntax errors name the file and line.
YAML::Node load_yaml_file(const std::string& path);
// Applies `--set a.b.c=value` overrides (value parsed as YAML). The key path must already exist in
// `root` unless `allow_new` is set, so a typo is an error, not a silently ignored setting.
void apply_yaml_override(YAML::Node& root, const std::string& assignment, bool allow_new = false);

class ConfigReader {
 public:
  // `file` is used in messages; `prefix` is the key path of `node` ("" at the root).
  ConfigReader(const YAML::Node& node, std::string file, std::string prefix = "");

  // Reads `key` into `value` if present (keeps the default otherwise). Wrong type: nb::Error.
  template <typename T>
  void get(const std::string& key, T& value) {
    const YAML::Node n = lookup(key);
    if (!n) return;
    try {
      value = n.as<T>();
    } catch (const YAML::Exception&) {
      error_at(n, key, "has the wrong type or value '" + YAML::Dump(n) + "'");
    }
  }
  // As get(), then the value (read or default) must lie in [lo, hi], else an error naming the key.
  template <typename T>
  void get(const std::string& key, T& value, T lo, T hi);
  // As get(), but the key must be present.
  template <typename T>
  void require(const std::string& key, T& value) {
    if (!lookup(key)) error("missing required key '" + path_of(key) + "'");
    get(key, value);
  }
  // A sub-mapping (an empty reader if absent).
  ConfigReader child(const std::string& key);
  bool has(const std::string& key) const;
  // Throws nb::Error naming every key of this mapping that no get/require/child call read.
  void finish() const;
  // Error that names the file and key (and line when known).
  [[noreturn]] void error(const std::string& message) const;
  [[noreturn]] void error_at(const YAML::Node& node, const std::string& key, const std::string& message) const;
  std::string path_of(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  YAML::Node lookup(const std::string& key);
  YAML::Node node_;
  std::string file_, prefix_;
  std::set<std::string> used_;
};

// Checks `value` is within [lo, hi], else reader.error naming the key.
template <typename T>
void check_range(const ConfigReader& reader, const std::string& key, T value, T lo, T hi) {
  if (value < lo || value > hi)
    reader.error("'" + reader.path_of(key) + "' = " + std::to_string(value) + " is outside [" + std::to_string(lo) +
                 ", " + std::to_string(hi) + "]");
}

template <typename T>
void ConfigReader::get(const std::string& key, T& value, T lo, T hi) {
  get(key, value);
  check_range(*this, key, value, lo, hi);
}

}  // namespace nb
