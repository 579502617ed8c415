// Locating ../shared/data for tests: NB_SHARED_DATA overrides; missing data skips locally, fails under CI.
#pragma once
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

namespace nb::test {

// Root of the shared data folder, or "" if absent (the caller then calls require_shared_data()).
std::string shared_data_dir();
// A path below the shared data root.
std::string shared_data(const std::string& relative);
// A fresh empty temporary directory for one test.
std::string temp_dir(const std::string& name);
// A temporary directory the test processes share (ctest runs each test in a process of its own): made once by
// make(dir) under an exclusive lock, then reused while `inputs` (the binaries that made it) keep their
// modification times; an incomplete one (a killed maker) is made again. Tests write their outputs elsewhere.
std::string shared_temp_dir(const std::string& name, const std::vector<std::string>& inputs,
                            const std::function<void(const std::string&)>& make);

}  // namespace nb::test

// Skips the test (or fails it when CI=true) if ../shared/data is missing.
#define NB_REQUIRE_SHARED_DATA()                                                          \
  do {                                                                                    \
    if (nb::test::shared_data_dir().empty()) {                                            \
      if (std::getenv("CI")) FAIL() << "shared data folder missing (set NB_SHARED_DATA)"; \
      GTEST_SKIP() << "shared data folder not found (../shared/data or NB_SHARED_DATA)";  \
    }                                                                                     \
  } while (0)
