// Seeded fuzzing of a reader: byte flips, numbers replaced by nan/inf/1e300, truncation, duplicated and
// dropped lines. A crash ends the test binary; the input that caused it is the file named last in the test's
// folder.
#pragma once
#include <functional>
#include <random>
#include <string>

namespace nb::test {

// One random edit of `text`.
std::string mutate(std::string text, std::mt19937& rng);

// Feeds 300 mutations of `valid` (1-3 edits each), written to a file, to `parse`, which reads and checks
// it. Only nb::Error may escape it; returns how many inputs were accepted.
int fuzz(const std::string& name, const std::string& valid, const std::function<void(const std::string&)>& parse);

}  // namespace nb::test
