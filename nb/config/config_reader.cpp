#include "nb/config/config_reader.h"

#include <algorithm>
#include <filesystem>
#include <optional>

namespace nb {

namespace {

namespace fs = std::filesystem;

// A copy made through the node API, so it has no line: the lines of a base or a --set value would be
// misread as lines of the file being read.
YAML::Node copy_without_lines(const YAML::Node& node) {
  YAML::Node copy;
  if (node.IsScalar()) {
    copy = node.Scalar();
    copy.SetTag(node.Tag());
  } else if (node.IsSequence()) {
    copy = YAML::Node(YAML::NodeType::Sequence);
    for (const YAML::Node& v : node) copy.push_back(copy_without_lines(v));
  } else if (node.IsMap()) {
    copy = YAML::Node(YAML::NodeType::Map);
    for (const auto& kv : node) copy[kv.first.Scalar()] = copy_without_lines(kv.second);
  }
  return copy;
}

// The first key repeated within one mapping, as its key path and position. yaml-cpp keeps both and
// reads the first, so the later one would be silently ignored.
std::optional<std::pair<std::string, YAML::Mark>> repeated_key(const YAML::Node& node, const std::string& prefix) {
  if (node.IsSequence())
    for (const YAML::Node& v : node)
      if (auto r = repeated_key(v, prefix)) return r;
  if (!node.IsMap()) return std::nullopt;
  std::set<std::string> seen;
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar(), path = prefix.empty() ? key : prefix + "." + key;
    if (!seen.insert(key).second) return std::make_pair(path, kv.first.Mark());
    if (auto r = repeated_key(kv.second, path)) return r;
  }
  return std::nullopt;
}

// Adds to `own` every key of `base` that it lacks or leaves empty, merging mappings that both have.
void inherit(YAML::Node own, const YAML::Node& base) {
  for (const auto& kv : base) {
    const std::string key = kv.first.Scalar();
    const YAML::Node mine = own[key];
    if (!mine || mine.IsNull())
      own[key] = copy_without_lines(kv.second);
    else if (mine.IsMap() && kv.second.IsMap())
      inherit(mine, kv.second);
  }
}

// load_yaml_file for one link of a base chain; `chain` holds the canonical paths of the files including it.
YAML::Node load_chain(const std::string& path, std::vector<fs::path>& chain) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, ":", e.mark.line + 1, ": YAML error: ", e.msg);
  }
  if (const auto r = repeated_key(root, "")) fail(path, ":", r->second.line + 1, ": duplicate key '", r->first, "'");
  if (!root.IsMap() || !root["base"]) return root;

  const YAML::Node base = root["base"];
  const int line = base.Mark().line + 1;
  if (!base.IsScalar()) fail(path, ":", line, ": 'base' must name a YAML file");
  const fs::path base_path = fs::path(path).parent_path() / base.Scalar();
  if (!fs::is_regular_file(base_path)) fail(path, ":", line, ": base file not found: ", base_path.string());
  chain.push_back(fs::canonical(path));
  const fs::path id = fs::canonical(base_path);
  if (std::find(chain.begin(), chain.end(), id) != chain.end()) {
    std::string cycle;
    for (const fs::path& p : chain) cycle += p.string() + " -> ";
    fail(path, ":", line, ": base cycle: ", cycle, id.string());
  }
  const YAML::Node inherited = load_chain(base_path.string(), chain);
  chain.pop_back();
  if (!inherited.IsMap() && !inherited.IsNull()) fail(base_path.string(), ": a base must be a mapping of key: value");
  root.remove("base");
  inherit(root, inherited);
  return root;
}

}  // namespace

YAML::Node load_yaml_file(const std::string& path) {
  if (!fs::exists(path)) fail("config file not found: ", path);
  if (fs::is_directory(path)) fail(path, ": is a folder, expected a YAML file");  // yaml-cpp reads it as empty
  std::vector<fs::path> chain;
  return load_chain(path, chain);
}

void apply_yaml_override(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) fail("--set expects key.path=value, got '", assignment, "'");
  const std::string key = assignment.substr(0, eq);
  YAML::Node parsed;
  try {
    parsed = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    fail("--set ", key, ": cannot parse value: ", e.msg);
  }
  // A null would drop the key and leave its default in force without a word.
  if (parsed.IsNull()) fail("--set ", key, ": no value (write ", key, "=VALUE)");
  if (const auto r = repeated_key(parsed, "")) fail("--set ", key, ": duplicate key '", r->first, "'");
  const YAML::Node value = copy_without_lines(parsed);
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
    if (!cur.IsMap()) {
      if (i > 0) fail("--set ", key, ": '", parts[i - 1], "' is not a mapping");
      if (cur.IsNull()) fail("--set ", key, ": unknown key '", parts[i], "' (the config is empty)");
      fail("--set ", key, ": the config is not a mapping of key: value");
    }
    if (!cur[parts[i]]) fail("--set ", key, ": unknown key '", parts[i], "'");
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
  if (node_ && !node_.IsNull() && !node_.IsMap()) error_at(node_, "", "must be a mapping of key: value");
}

YAML::Node ConfigReader::lookup(const std::string& key) {
  used_.insert(key);
  if (!node_ || node_.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node n = node_[key];
  if (n && n.IsNull()) return YAML::Node(YAML::NodeType::Undefined);  // "key:" with no value keeps the default
  return n;
}

bool ConfigReader::has(const std::string& key) const { return node_ && node_.IsMap() && node_[key]; }

ConfigReader ConfigReader::child(const std::string& key) { return ConfigReader(lookup(key), file_, path_of(key)); }

void ConfigReader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown, at;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (used_.count(k)) continue;
    if (unknown.empty()) at = where(kv.first);
    unknown += (unknown.empty() ? "'" : ", '") + path_of(k) + "'";
  }
  if (!unknown.empty()) fail(at, ": unknown key ", unknown);
}

std::string ConfigReader::where(const YAML::Node& node) const {
  const int line = node.Mark().line;
  return line >= 0 ? file_ + ":" + std::to_string(line + 1) : file_;
}

void ConfigReader::error(const std::string& message) const { fail(file_, ": ", message); }

void ConfigReader::error_at(const YAML::Node& node, const std::string& key, const std::string& message) const {
  fail(where(node), ": '", path_of(key), "' ", message);
}

}  // namespace nb
