// Reads a text file line by line, keeping the file name and line number for error messages.
#pragma once
#include <fstream>
#include <string>
#include <vector>

namespace nb {

class LineReader {
 public:
  explicit LineReader(std::string path);  // throws nb::Error if the file cannot be opened or is a folder
  // Next non-empty line (comments starting with '#' skipped); false at end of file.
  bool next(std::string& line);
  int line_number() const { return line_no_; }
  const std::string& path() const { return path_; }
  // "path:line: " prefix for messages.
  std::string where() const;
  // Parses every whitespace-separated token of `line` as a finite double; error naming file and line otherwise.
  std::vector<double> numbers(const std::string& line) const;
  [[noreturn]] void error(const std::string& message) const;

 private:
  std::string path_;
  std::ifstream in_;
  int line_no_ = 0;
};

}  // namespace nb
