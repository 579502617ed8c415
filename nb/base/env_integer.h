// Whole numbers read from environment variables (NB_CPU_CACHE_MIB, WORLD_SIZE, RANK, ...), refused by name.
#pragma once

namespace nb {

// The value of environment variable `name`, or `fallback` when it is unset or empty. Anything but a whole
// number in [lo, hi] stops with "<name>: expected a whole number<unit> from <lo> to <hi>, got '<value>'"
// (unit e.g. " of MiB").
long long env_integer(const char* name, long long fallback, long long lo, long long hi, const char* unit = "");

}  // namespace nb
