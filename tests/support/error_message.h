// The message of the nb::Error that a call throws ("" if it throws none), for tests of error texts.
#pragma once
#include <functional>
#include <string>

#include "nb/base/error.h"

namespace nb::test {

inline std::string error_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const nb::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace nb::test
