// Hashing and band-limited value noise: the deterministic randomness behind the synthetic world.
// Patterns take a pixel footprint (world units) and fade out detail finer than it, so they do not alias.
#pragma once
#include <cmath>
#include <cstdint>

namespace nb::synth {

// Integer mixing (murmur3's finaliser) of a seed and up to three coordinates.
inline uint32_t mix32(uint32_t h) {
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}
inline uint32_t hash(uint32_t seed, int32_t a, int32_t b = 0, int32_t c = 0) {
  uint32_t h = mix32(seed ^ (static_cast<uint32_t>(a) * 0x27d4eb2du));
  if (b | c) h = mix32(h ^ (static_cast<uint32_t>(b) * 0x165667b1u) ^ (static_cast<uint32_t>(c) * 0xd3a2646cu));
  return h;
}
inline uint32_t fold_seed(uint64_t seed) {
  return mix32(static_cast<uint32_t>(seed) ^ mix32(static_cast<uint32_t>(seed >> 32)));
}
// Uniform in [0, 1) from a hash.
inline float unit(uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }
// Uniform in [lo, hi) from a hash.
inline float uniform(uint32_t h, float lo, float hi) { return lo + (hi - lo) * unit(h); }

// Smooth value noise in [0, 1] on a unit lattice (quintic interpolation of hashed corner values).
float value_noise(float x, float y, uint32_t seed);
// `octaves` octaves of value noise, the first of wavelength `wavelength`, each next one half as long with
// half the amplitude; result in [0, 1] (mean 0.5). An octave fades to its mean as the footprint grows
// from a quarter to a half of its wavelength.
float fbm(float x, float y, uint32_t seed, float wavelength, int octaves, float footprint);
// Fraction of a pixel of width `footprint` centred at x that lies in [a, b] (a box-filtered pulse).
float filtered_pulse(float x, float a, float b, float footprint);
// The same for the pulse [a, b] repeated with `period` (0 <= a < b <= period).
float filtered_periodic_pulse(float x, float period, float a, float b, float footprint);
inline float smoothstep(float e0, float e1, float x) {
  const float t = std::fmin(1.0f, std::fmax(0.0f, (x - e0) / (e1 - e0)));
  return t * t * (3 - 2 * t);
}

}  // namespace nb::synth
