#include "nb/io/line_reader.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "nb/base/error.h"
#include "nb/io/path_checks.h"

namespace nb {

LineReader::LineReader(std::string path) : path_(std::move(path)) {
  require_input_file(path_);  // an ifstream opens a folder and reads it as an empty file
  in_.open(path_);
  if (!in_) fail("cannot open ", path_);
}

bool LineReader::next(std::string& line) {
  while (std::getline(in_, line)) {
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    return true;
  }
  return false;
}

std::string LineReader::where() const { return path_ + ":" + std::to_string(line_no_) + ": "; }

void LineReader::error(const std::string& message) const { throw Error(where() + message); }

std::vector<double> LineReader::numbers(const std::string& line) const {
  std::vector<double> values;
  std::istringstream is(line);
  std::string token;
  while (is >> token) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE) error("not a number: '" + token + "'");
    if (!std::isfinite(v)) error("not a finite number: '" + token + "'");  // strtod reads "nan" and "inf"
    values.push_back(v);
  }
  return values;
}

}  // namespace nb
