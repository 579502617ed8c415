// User-facing errors (the bottom layer of the core): bad input files, keys, arguments. Executables print
// the message without a stack dump.
#pragma once
#include <sstream>
#include <stdexcept>
#include <string>

namespace nb {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Error("file.txt:12: expected 12 numbers, got 11") in one expression: fail("file.txt", ':', 12, ...).
template <typename... Args>
[[noreturn]] void fail(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  throw Error(os.str());
}

}  // namespace nb
