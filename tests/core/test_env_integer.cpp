// Whole numbers from environment variables: unset or empty gives the fallback; garbage, overflow and values
// out of range are refused naming the variable, the range and the value.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "nb/base/env_integer.h"
#include "nb/base/error.h"

namespace {

std::string refusal(const char* value, long long lo, long long hi) {
  setenv("NB_TEST_ENV_INTEGER", value, 1);
  try {
    nb::env_integer("NB_TEST_ENV_INTEGER", 7, lo, hi, " of MiB");
  } catch (const nb::Error& e) {
    return e.what();
  }
  return "";
}

TEST(EnvInteger, FallbackWhenUnsetOrEmptyValueWhenInRange) {
  unsetenv("NB_TEST_ENV_INTEGER");
  EXPECT_EQ(nb::env_integer("NB_TEST_ENV_INTEGER", 7, 0, 10), 7);
  setenv("NB_TEST_ENV_INTEGER", "", 1);
  EXPECT_EQ(nb::env_integer("NB_TEST_ENV_INTEGER", 7, 0, 10), 7);
  for (const auto& [text, value] : {std::pair{"0", 0ll}, {"10", 10ll}, {"-3", -3ll}, {"+4", 4ll}}) {
    setenv("NB_TEST_ENV_INTEGER", text, 1);
    EXPECT_EQ(nb::env_integer("NB_TEST_ENV_INTEGER", 7, -5, 10), value) << text;
  }
  unsetenv("NB_TEST_ENV_INTEGER");
}

TEST(EnvInteger, RefusesWhatIsNotAWholeNumberInRange) {
  for (const char* bad : {"lots", "3x", "2.5", " ", "11", "-1", "99999999999999999999"})
    EXPECT_EQ(refusal(bad, 0, 10),
              std::string("NB_TEST_ENV_INTEGER: expected a whole number of MiB from 0 to 10, got '") + bad + "'")
        << bad;
  unsetenv("NB_TEST_ENV_INTEGER");
}

}  // namespace
