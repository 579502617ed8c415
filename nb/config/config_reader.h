// Validated YAML configuration: typed reads with defaults, errors that name the file, line and key
// path, and unknown keys rejected. Modules describe their settings as a struct plus a read() function.
#pragma once
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "nb/base/error.h"

namespace nb {

// Loads a YAML file; syntax errors and keys repeated in one mapping name the file and line. A top-level
// `base: other.yaml` (relative to the file) is loaded first and overridden key by key by the file's own
// keys (mappings merged, other values replaced); bases may chain. A missing base or a cycle is an error
// naming the file. Inherited values have no line in later messages: only the file read is named.
YAML::Node load_yaml_file(const std::string& path);
// Applies `--set a.b.c=value` overrides (value parsed as YAML). The key path must already exist in
// `root`, so a typo is an error, not a silently ignored setting.
void apply_yaml_override(YAML::Node& root, const std::string& assignment);

// Whether every floating-point number in `value` is finite (true for other types): NaN passes every
// range check written as `v < lo || v > hi`, and neither NaN nor inf is a meaningful setting.
template <typename T>
bool all_finite(const T& value) {
  if constexpr (std::is_floating_point_v<T>)
    return std::isfinite(value);
  else
    return true;
}
template <typename T>
bool all_finite(const std::vector<T>& values) {
  for (const T& v : values)
    if (!all_finite(v)) return false;
  return true;
}

class ConfigReader {
 public:
  // `file` is used in messages; `prefix` is the key path of `node` ("" at the root).
  ConfigReader(const YAML::Node& node, std::string file, std::string prefix = "");

  // Reads `key` into `value` if present (keeps the default otherwise). Wrong type, NaN or inf: nb::Error.
  template <typename T>
  void get(const std::string& key, T& value) {
    const YAML::Node n = lookup(key);
    if (!n) return;
    T read = value;
    try {
      read = n.as<T>();
    } catch (const YAML::Exception&) {
      error_at(n, key, "has the wrong type or value '" + YAML::Dump(n) + "'");
    }
    if (!all_finite(read)) error_at(n, key, "must be finite, got '" + YAML::Dump(n) + "'");
    value = std::move(read);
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
  // "file:line" where the node's line is known (not for values inherited from a base or set by --set).
  std::string where(const YAML::Node& node) const;
  YAML::Node node_;
  std::string file_, prefix_;
  std::set<std::string> used_;
};

// Checks `value` is finite and within [lo, hi], else reader.error naming the key.
template <typename T>
void check_range(const ConfigReader& reader, const std::string& key, T value, T lo, T hi) {
  // Written so that NaN fails: every comparison with it is false.
  if (!(value >= lo && value <= hi) || !all_finite(value))
    reader.error("'" + reader.path_of(key) + "' = " + std::to_string(value) + " is outside [" + std::to_string(lo) +
                 ", " + std::to_string(hi) + "]");
}

template <typename T>
void ConfigReader::get(const std::string& key, T& value, T lo, T hi) {
  get(key, value);
  check_range(*this, key, value, lo, hi);
}

}  // namespace nb
