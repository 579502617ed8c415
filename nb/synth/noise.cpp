#include "nb/synth/noise.h"

namespace nb::synth {

float value_noise(float x, float y, uint32_t seed) {
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  float u = x - fx, v = y - fy;
  u = u * u * u * (u * (u * 6 - 15) + 10);
  v = v * v * v * (v * (v * 6 - 15) + 10);
  // One mixing round per lattice point (the full hash() would cost four): the noise's hot loop.
  auto lattice = [seed](int i, int j) {
    return unit(mix32(seed ^ (static_cast<uint32_t>(i) * 0x8da6b343u) ^ (static_cast<uint32_t>(j) * 0xd8163841u)));
  };
  const float a = lattice(ix, iy), b = lattice(ix + 1, iy), c = lattice(ix, iy + 1), d = lattice(ix + 1, iy + 1);
  return (a + (b - a) * u) + ((c + (d - c) * u) - (a + (b - a) * u)) * v;
}

float fbm(float x, float y, uint32_t seed, float wavelength, int octaves, float footprint) {
  // Octave k has weight 2^-k and fades as 1 - smoothstep(1/4, 1/2, footprint / wavelength_k); once one
  // is gone all finer ones are, and a filtered-out octave contributes its mean 0.5.
  const float norm = 2 * (1 - std::ldexp(1.0f, -octaves));
  float sum = 0, amp = 1, inv = 1 / wavelength;
  for (int k = 0; k < octaves; ++k, inv *= 2, amp *= 0.5f) {
    const float r = footprint * inv;
    if (r >= 0.5f) break;
    const float keep = 1 - smoothstep(0.25f, 0.5f, r);
    sum += amp * keep * (value_noise(x * inv, y * inv, seed + 977u * static_cast<uint32_t>(k)) - 0.5f);
  }
  return 0.5f + sum / norm;
}

float filtered_pulse(float x, float a, float b, float footprint) {
  const float h = 0.5f * std::fmax(footprint, 1e-4f);
  const float lo = std::fmax(x - h, a), hi = std::fmin(x + h, b);
  return hi > lo ? (hi - lo) / (2 * h) : 0.0f;
}

namespace {
// Integral over [0, x] of the periodic pulse [a, b] with period p.
float pulse_integral(float x, float p, float a, float b) {
  const float n = std::floor(x / p);
  const float r = x - n * p;
  return n * (b - a) + std::fmin(std::fmax(r - a, 0.0f), b - a);
}
}  // namespace

float filtered_periodic_pulse(float x, float period, float a, float b, float footprint) {
  const float w = std::fmax(footprint, 1e-4f);
  if (w >= 4 * period) return (b - a) / period;  // many periods inside the pixel: the mean
  return (pulse_integral(x + 0.5f * w, period, a, b) - pulse_integral(x - 0.5f * w, period, a, b)) / w;
}

}  // namespace nb::synth
