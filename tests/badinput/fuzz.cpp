#include "badinput/fuzz.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cstring>
#include <iostream>

#include "badinput/fixtures.h"
#include "nb/base/error.h"
#include "support/test_data.h"

namespace nb::test {
namespace {

constexpr int kMutations = 300;  // per format

}  // namespace

std::string mutate(std::string text, std::mt19937& rng) {
  const auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  if (text.empty()) return text;
  switch (pick(5)) {
    case 0:  // a byte set to any value
      text[pick(text.size())] = static_cast<char>(pick(256));
      break;
    case 1: {  // a number replaced by a non-finite or absurd one
      std::vector<std::pair<size_t, size_t>> numbers;
      for (size_t i = 0; i < text.size();) {
        if (std::isdigit(static_cast<unsigned char>(text[i]))) {
          size_t j = i;
          while (j < text.size() &&
                 (std::isdigit(static_cast<unsigned char>(text[j])) || std::strchr(".eE+-", text[j])))
            ++j;
          numbers.emplace_back(i, j - i);
          i = j;
        } else {
          ++i;
        }
      }
      if (numbers.empty()) break;
      static const char* const kValues[] = {"nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "0", "-0", "1e12", "-1"};
      const auto [at, length] = numbers[pick(numbers.size())];
      text.replace(at, length, kValues[pick(std::size(kValues))]);
      break;
    }
    case 2:  // truncated
      text.resize(pick(text.size()));
      break;
    default: {  // a line duplicated (3) or dropped (4)
      std::vector<size_t> starts{0};
      for (size_t i = 0; i + 1 < text.size(); ++i)
        if (text[i] == '\n') starts.push_back(i + 1);
      const size_t k = pick(starts.size()), begin = starts[k];
      const size_t end = k + 1 < starts.size() ? starts[k + 1] : text.size();
      const std::string line = text.substr(begin, end - begin);
      if (pick(2))
        text.insert(end, line.back() == '\n' ? line : "\n" + line);
      else
        text.erase(begin, end - begin);
    }
  }
  return text;
}

int fuzz(const std::string& name, const std::string& valid, const std::function<void(const std::string&)>& parse) {
  const std::string path = temp_dir("badinput_fuzz_" + name) + "/input";
  write_text(path, valid);
  parse(path);  // the unmutated input is accepted
  std::mt19937 rng(2024);
  int accepted = 0;
  for (int i = 0; i < kMutations; ++i) {
    std::string text = valid;
    for (int e = std::uniform_int_distribution<int>(1, 3)(rng); e > 0; --e) text = mutate(text, rng);
    write_text(path, text);
    try {
      parse(path);
      ++accepted;
    } catch (const Error&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << typeid(e).name() << ": " << e.what();
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << name << " mutation " << i << " failed on this input:\n" << text;
      break;
    }
  }
  std::cout << name << ": " << accepted << " of " << kMutations << " mutations accepted\n";
  return accepted;
}

}  // namespace nb::test
