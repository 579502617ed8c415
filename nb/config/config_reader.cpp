#include "nb/config/config_reader.h"

#include <filesystem>

namespace nb {

YAML::Node load_yaml_file(const std::string& path) {
  if (!std::filesystem::exists(path)) fail("config file not found: ", path);
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, ":", e.mark.line + 1, ": YAML error: ", e.msg);
  }
}

void apply_yaml_override(YAML::Node& root, const std::string& assignment, bool allow_new) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) fail("--set expects key.path=value, got '", assignment, "'");
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    fail("--set ", key, ": cannot parse value: ", e.msg);
  }
  // Walk the path; yaml-cpp nodes are handles, so assigning through `cur` edits `root`.
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node cur = root;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (!cur.IsMap() && !(allow_new && cur.IsNull())) fail("--set ", key, ": '", parts[i - 1], "' is not a mapping");
    if (!allow_new && !cur[parts[i]]) fail("--set ", key, ": unknown key '", parts[i], "'");
    if (i + 1 == parts.size()) {
      cur[parts[i]] = value;
    } else {
      YAML::Node next = cur[parts[i]];
      cur.reset(next);
    }
  }
}

ConfigReader::ConfigReader(const YAML::Node& node, std::string file, std::string prefix)
    : node_(node), file_(std::move(file)), prefix_(std::move(prefix)) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    error_at(node_, "", "must be a mapping of key: value");
}

YAML::Node ConfigReader::lookup(const std::string& key) {
  used_.insert(key);
  if (!node_ || node_.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node n = node_[key];
  if (n && n.IsNull()) return YAML::Node(YAML::NodeType::Undefined);  // "key:" with no value keeps the default
  return n;
}

bool ConfigReader::has(const std::string& key) const { return node_ && node_.IsMap() && node_[key]; }

ConfigReader ConfigReader::child(const std::string& key) {
  return ConfigReader(lookup(key), file_, path_of(key));
}

void ConfigReader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown;
  int line = -1;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (used_.count(k)) continue;
    if (line < 0) line = kv.first.Mark().line + 1;
    unknown += (unknown.empty() ? "'" : ", '") + path_of(k) + "'";
  }
  if (!unknown.empty()) fail(file_, ":", line, ": unknown key ", unknown);
}

void ConfigReader::error(const std::string& message) const { fail(file_, ": ", message); }

void ConfigReader::error_at(const YAML::Node& node, const std::string& key, const std::string& message) const {
  const int line = node.Mark().line;
  fail(file_, line >= 0 ? ":" + std::to_string(line + 1) : std::string(), ": '", path_of(key), "' ", message);
}

}  // namespace nb
