#include "nb/base/env_integer.h"

#include <cerrno>
#include <cstdlib>

#include "nb/base/error.h"

namespace nb {

long long env_integer(const char* name, long long fallback, long long lo, long long hi, const char* unit) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v, &end, 10);
  if (end == v || *end != '\0' || errno == ERANGE || x < lo || x > hi)
    fail(name, ": expected a whole number", unit, " from ", lo, " to ", hi, ", got '", v, "'");
  return x;
}

}  // namespace nb
