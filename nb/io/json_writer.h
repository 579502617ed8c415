// A small streaming JSON writer for reports and JSONL logs (no JSON library is packaged here).
#pragma once
#include <ostream>
#include <string>
#include <vector>

namespace nb {

class JsonWriter {
 public:
  // pretty: newlines + two-space indent; otherwise one line (for JSONL).
  explicit JsonWriter(std::ostream& os, bool pretty = true) : os_(os), pretty_(pretty) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& k);
  JsonWriter& value(double v);  // NaN and Inf are written as null
  JsonWriter& value(long long v);
  JsonWriter& value(int v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(size_t v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(const std::string& v);
  JsonWriter& value(const char* v) { return value(std::string(v)); }
  JsonWriter& value(const std::vector<double>& v);
  template <typename T>
  JsonWriter& field(const std::string& k, const T& v) {
    key(k);
    return value(v);
  }

 private:
  void before_value();
  void newline();
  std::ostream& os_;
  bool pretty_;
  std::vector<bool> has_items_;  // per open container: whether it already holds an item
  bool after_key_ = false;
};

std::string json_escape(const std::string& s);

}  // namespace nb
