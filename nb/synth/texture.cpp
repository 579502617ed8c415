#include "nb/synth/texture.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "nb/synth/noise.h"

namespace nb::synth {
namespace {

using Eigen::Vector3f;
constexpr float kRoadHalf = static_cast<float>(StreetGrid::kRoadHalf);

inline Vector3f mix(const Vector3f& a, const Vector3f& b, float t) { return a + (b - a) * t; }
inline Vector3f jitter(const Vector3f& c, uint32_t h, float amount) {
  return c + Vector3f(uniform(hash(h, 1), -amount, amount), uniform(hash(h, 2), -amount, amount),
                      uniform(hash(h, 3), -amount, amount));
}
// Contrast around 1: 1 + c (n - 0.5) * 2 for n in [0, 1].
inline float vary(float n, float c) { return 1 + c * (2 * n - 1); }

// Lambert with a fixed sun and sky ambient; the same for every viewpoint.
float lighting(int axis, float sign) {
  static const Vector3f sun = Vector3f(0.5f, -0.75f, 0.45f).normalized();
  return 0.55f + 0.5f * std::max(0.0f, sign * sun[axis]);
}

Vector3f asphalt(float x, float z, uint32_t s, float fp) {
  // Large tar stains and wear, then aggregate grain from 1 m down: contrast at every scale a camera
  // at 416x128 resolves on the road, where photometric learning needs gradients.
  float g = 0.30f * vary(fbm(x, z, s, 6, 3, fp), 0.3f) * vary(fbm(x, z, s + 3, 1.0f, 5, fp), 0.45f);
  // Repair patches: rectangles inside 5 m cells, edges inside the cell so the per-cell hash never shows.
  const float cx = std::floor(x / 5), cz = std::floor(z / 5);
  const uint32_t h = hash(s, 31, static_cast<int>(cx), static_cast<int>(cz));
  if (unit(h) < 0.15f) {
    const float u = x - cx * 5, v = z - cz * 5;
    const float a = uniform(hash(h, 1), 0.3f, 1.5f), b = uniform(hash(h, 2), 3.0f, 4.7f);
    const float c = uniform(hash(h, 3), 0.3f, 1.5f), d = uniform(hash(h, 4), 3.0f, 4.7f);
    const float m = filtered_pulse(u, a, b, fp) * filtered_pulse(v, c, d, fp);
    g *= 1 + m * (unit(hash(h, 5)) < 0.5f ? -0.3f : 0.35f);
  }
  return Vector3f(g, g, g * 1.03f);
}

Vector3f ground(const StreetGrid& streets, const Vector3f& p, uint32_t seed, float fp) {
  const float x = p.x(), z = p.z();
  const GroundInfo g = streets.ground(x, z);
  const Vector3f white(0.85f, 0.85f, 0.82f);
  switch (g.kind) {
    case GroundKind::crossing:
      return asphalt(x, z, seed, fp);
    case GroundKind::road: {
      Vector3f c = asphalt(x, z, seed, fp);
      const float a = g.across, s = g.along;
      float paint = 0;
      if (g.to_crossing > 2) paint += filtered_pulse(a, -0.07f, 0.07f, fp) * filtered_periodic_pulse(s, 9, 0, 3, fp);
      if (g.to_crossing > 1) paint += filtered_pulse(std::abs(a), 2.95f, 3.07f, fp);
      if (g.to_crossing > 0.5f && g.to_crossing < 3.5f && std::abs(a) < 4.5f)
        paint += filtered_periodic_pulse(a + 10, 1.0f, 0, 0.5f, fp) * filtered_pulse(g.to_crossing, 0.5f, 3.5f, fp);
      if (paint > 0) c = mix(c, white * vary(fbm(x, z, seed + 5, 2, 4, fp), 0.1f), std::min(paint, 1.0f) * 0.9f);
      const float kerb = filtered_pulse(std::abs(a), kRoadHalf - 0.18f, kRoadHalf, fp);
      return mix(c, Vector3f(0.62f, 0.62f, 0.6f), kerb);
    }
    case GroundKind::pavement: {
      const float tile = 0.45f;
      const float grout =
          std::max(filtered_periodic_pulse(x, tile, 0, 0.03f, fp), filtered_periodic_pulse(z, tile, 0, 0.03f, fp));
      const float n = value_noise(x / tile, z / tile, seed + 41);
      const float fade = 1 - smoothstep(0.1f, 0.25f, fp);
      const Vector3f base =
          Vector3f(0.6f, 0.57f, 0.52f) * vary(fbm(x, z, seed + 43, 6, 4, fp), 0.25f) * (1 + 0.15f * fade * (2 * n - 1));
      return mix(base, Vector3f(0.35f, 0.34f, 0.32f), grout);
    }
    case GroundKind::interior:
    default: {
      const float grass = smoothstep(0.35f, 0.65f, fbm(x, z, seed + 51, 12, 2, fp));
      const Vector3f dirt = Vector3f(0.45f, 0.38f, 0.28f), green = Vector3f(0.28f, 0.42f, 0.18f);
      return mix(dirt, green, grass) * vary(fbm(x, z, seed + 53, 2, 5, fp), 0.35f);
    }
  }
}

const std::array<Vector3f, 12> kWalls = {
    Vector3f(0.85f, 0.78f, 0.62f), Vector3f(0.90f, 0.82f, 0.50f), Vector3f(0.85f, 0.55f, 0.45f),
    Vector3f(0.60f, 0.68f, 0.75f), Vector3f(0.88f, 0.88f, 0.85f), Vector3f(0.62f, 0.78f, 0.66f),
    Vector3f(0.78f, 0.60f, 0.32f), Vector3f(0.60f, 0.28f, 0.20f), Vector3f(0.45f, 0.25f, 0.18f),
    Vector3f(0.78f, 0.66f, 0.45f), Vector3f(0.55f, 0.55f, 0.53f), Vector3f(0.40f, 0.40f, 0.42f)};
const std::array<Vector3f, 8> kSigns = {Vector3f(0.8f, 0.1f, 0.1f),   Vector3f(0.1f, 0.3f, 0.75f),
                                        Vector3f(0.9f, 0.75f, 0.1f),  Vector3f(0.1f, 0.55f, 0.25f),
                                        Vector3f(0.95f, 0.45f, 0.1f), Vector3f(0.5f, 0.15f, 0.6f),
                                        Vector3f(0.1f, 0.1f, 0.1f),   Vector3f(0.9f, 0.9f, 0.9f)};
const std::array<Vector3f, 8> kCars = {Vector3f(0.7f, 0.08f, 0.08f),  Vector3f(0.1f, 0.2f, 0.55f),
                                       Vector3f(0.7f, 0.7f, 0.72f),   Vector3f(0.06f, 0.06f, 0.07f),
                                       Vector3f(0.9f, 0.9f, 0.88f),   Vector3f(0.1f, 0.35f, 0.2f),
                                       Vector3f(0.45f, 0.45f, 0.48f), Vector3f(0.85f, 0.7f, 0.2f)};

// A building face: wall material, window grid, a ground floor with shop fronts or doors, a plinth.
Vector3f facade(const Box& b, int axis, const Vector3f& p, float fp) {
  const uint32_t s = b.seed;
  const float u = axis == 0 ? p.z() - b.lo.z() : p.x() - b.lo.x();
  const float len = axis == 0 ? b.hi.z() - b.lo.z() : b.hi.x() - b.lo.x();
  const float v = -p.y(), top = -b.lo.y();
  const float wu = axis == 0 ? p.z() : p.x();  // world coordinate along the wall (noise continuity)
  const int kind = static_cast<int>(unit(hash(s, 1)) * 4);
  Vector3f wall = jitter(kWalls[hash(s, 2) % kWalls.size()], hash(s, 3), 0.06f);
  // Wall material.
  if (kind == 1) {  // bricks: mortar lines, visible only when close
    const float row = std::floor(v / 0.075f);
    const float joint = filtered_periodic_pulse(wu + (static_cast<int>(row) % 2) * 0.125f, 0.25f, 0, 0.012f, fp);
    const float mortar = std::max(filtered_periodic_pulse(v, 0.075f, 0, 0.012f, fp), joint);
    wall = mix(wall * vary(fbm(wu, v, s + 7, 1.0f, 5, fp), 0.25f), Vector3f(0.7f, 0.68f, 0.62f), mortar * 0.6f);
  } else if (kind == 2) {  // concrete panels
    const float pw = uniform(hash(s, 4), 1.5f, 3.0f);
    const float lines =
        std::max(filtered_periodic_pulse(u, pw, 0, 0.05f, fp), filtered_periodic_pulse(v, 1.5f, 0, 0.05f, fp));
    wall = mix(wall * vary(fbm(wu, v, s + 7, 3.0f, 5, fp), 0.2f), wall * 0.55f, lines);
  } else {  // plaster with stains
    wall *= vary(fbm(wu, v, s + 7, 2.0f, 5, fp), 0.2f);
  }
  wall *= vary(fbm(wu, v, s + 9, 12.0f, 2, fp), 0.25f);  // weathering: large-scale and distinct per place

  // Upper floors: a grid of windows centred on the wall.
  const float fh = uniform(hash(s, 10), 2.8f, 3.6f);
  const float sp = kind == 3 ? uniform(hash(s, 11), 1.6f, 2.4f) : uniform(hash(s, 11), 2.2f, 4.0f);
  const float ww = sp * (kind == 3 ? uniform(hash(s, 12), 0.75f, 0.9f) : uniform(hash(s, 12), 0.35f, 0.6f));
  const float wh = kind == 3 ? fh * 0.7f : uniform(hash(s, 13), 1.2f, 1.8f);
  const float sill = kind == 3 ? fh * 0.15f : uniform(hash(s, 14), 0.7f, 1.0f);
  const int n = std::max(1, static_cast<int>(len / sp));
  const float uw = u - 0.5f * (len - n * sp);
  Vector3f c = wall;
  if (v > fh) {
    const float mx = filtered_periodic_pulse(uw + 100 * sp, sp, 0.5f * (sp - ww), 0.5f * (sp + ww), fp) *
                     filtered_pulse(uw, 0, n * sp, fp);
    const float my = filtered_periodic_pulse(v, fh, sill, sill + wh, fp) * filtered_pulse(v, fh, top - 0.6f, fp);
    const float m = mx * my;
    if (m > 0) {
      const uint32_t hw = hash(s, 15, static_cast<int>(std::floor(uw / sp)), static_cast<int>(std::floor(v / fh)));
      Vector3f glass = Vector3f(0.12f, 0.16f, 0.22f) * uniform(hash(hw, 1), 0.7f, 1.6f);
      const float r = unit(hash(hw, 2));
      if (r < 0.12f)
        glass = Vector3f(0.85f, 0.72f, 0.42f);  // lit
      else if (r < 0.4f) {                      // curtains in the upper part
        const float vv = std::fmod(v, fh) - sill;
        glass = mix(glass, jitter(Vector3f(0.75f, 0.7f, 0.62f), hash(hw, 3), 0.1f),
                    filtered_pulse(vv, wh * uniform(hash(hw, 4), 0.3f, 0.7f), wh, fp));
      }
      // A lighter frame around the glass.
      const float fu = std::fmod(uw + 100 * sp, sp) - 0.5f * (sp - ww), fv = std::fmod(v, fh) - sill;
      const float inner = filtered_pulse(fu, 0.08f, ww - 0.08f, fp) * filtered_pulse(fv, 0.08f, wh - 0.08f, fp);
      const Vector3f frame = unit(hash(s, 16)) < 0.5f ? Vector3f(0.9f, 0.9f, 0.88f) : Vector3f(0.3f, 0.22f, 0.15f);
      c = mix(c, mix(frame, glass, inner), m);
    }
    // A cornice band under the roof.
    c = mix(c, wall * 0.7f, filtered_pulse(v, top - 0.45f, top - 0.15f, fp));
  } else {
    // Ground floor: shop fronts with a sign, or doors.
    if (unit(hash(s, 20)) < 0.5f) {
      const float shop = uniform(hash(s, 21), 4.0f, 7.0f);
      const float su = u + 100 * shop;
      const float m =
          filtered_periodic_pulse(su, shop, 0.6f, shop - 0.6f, fp) * filtered_pulse(v, 0.45f, fh - 1.05f, fp);
      const uint32_t hs = hash(s, 22, static_cast<int>(std::floor(su / shop)));
      c = mix(c, Vector3f(0.1f, 0.13f, 0.16f) * uniform(hash(hs, 1), 0.8f, 2.5f), m);
      const Vector3f sign = jitter(kSigns[hash(hs, 2) % kSigns.size()], hash(hs, 3), 0.05f);
      const float band = filtered_pulse(v, fh - 0.9f, fh - 0.2f, fp);
      const float letter_cell = std::floor(su / 0.45f);
      const float letters = (unit(hash(hs, 4, static_cast<int>(letter_cell))) < 0.7f ? 1.0f : 0.0f) *
                            filtered_periodic_pulse(su, 0.45f, 0.1f, 0.35f, fp) *
                            filtered_pulse(v, fh - 0.75f, fh - 0.35f, fp) *
                            filtered_pulse(std::fmod(su, shop), 0.8f, shop - 0.8f, fp);
      const Vector3f ink = sign.sum() > 1.5f ? Vector3f(0.05f, 0.05f, 0.05f) : Vector3f(0.95f, 0.95f, 0.9f);
      c = mix(c, mix(sign, ink, letters), band);
    } else {
      const float gap = uniform(hash(s, 23), 6.0f, 11.0f);
      const float du = u + 100 * gap;
      const uint32_t hd = hash(s, 24, static_cast<int>(std::floor(du / gap)));
      const float m =
          filtered_periodic_pulse(du, gap, 0.5f * gap - 0.6f, 0.5f * gap + 0.6f, fp) * filtered_pulse(v, 0, 2.2f, fp);
      c = mix(c, jitter(Vector3f(0.35f, 0.22f, 0.12f), hd, 0.1f), m);
    }
    c = mix(c, wall * 0.55f, filtered_pulse(v, 0, 0.4f, fp));  // plinth
  }
  return c * (1 - 0.25f * std::exp(-v / 0.6f));  // darker where the wall meets the ground
}

Vector3f car(const Box& b, int axis, const Vector3f& p, float fp) {
  const uint32_t s = b.seed;
  const Vector3f body = jitter(kCars[hash(s, 1) % kCars.size()], hash(s, 2), 0.04f);
  if (axis == 1) return body * vary(fbm(p.x(), p.z(), s, 1, 3, fp), 0.1f);
  const float v = -0.15f - p.y();  // height above the car's bottom
  const float height = -b.lo.y() - 0.15f;
  const bool long_side = (axis == 0) == ((b.hi.z() - b.lo.z()) > (b.hi.x() - b.lo.x()));
  const float u = axis == 0 ? p.z() - b.lo.z() : p.x() - b.lo.x();
  const float len = axis == 0 ? b.hi.z() - b.lo.z() : b.hi.x() - b.lo.x();
  Vector3f c = body;
  const float window =
      filtered_pulse(v, height - 0.55f, height - 0.08f, fp) * filtered_pulse(u, 0.25f, len - 0.25f, fp);
  c = mix(c, Vector3f(0.1f, 0.12f, 0.15f), window);
  if (long_side) {
    const float wheels = (filtered_pulse(u, 0.5f, 1.15f, fp) + filtered_pulse(u, len - 1.15f, len - 0.5f, fp)) *
                         filtered_pulse(v, 0, 0.5f, fp);
    c = mix(c, Vector3f(0.05f, 0.05f, 0.05f), wheels);
  } else {  // lights and a number plate
    const float lights = (filtered_pulse(u, 0.1f, 0.4f, fp) + filtered_pulse(u, len - 0.4f, len - 0.1f, fp)) *
                         filtered_pulse(v, 0.55f, 0.75f, fp);
    c = mix(c, Vector3f(0.9f, 0.75f, 0.5f), lights);
    c = mix(c, Vector3f(0.9f, 0.9f, 0.9f),
            filtered_pulse(u, 0.5f * len - 0.26f, 0.5f * len + 0.26f, fp) * filtered_pulse(v, 0.3f, 0.42f, fp));
  }
  return c * (1 - 0.5f * filtered_pulse(v, -0.2f, 0.12f, fp));
}

}  // namespace

Vector3f shade(const World& world, const Hit& hit, float fp, const std::vector<Box>* extra) {
  const float light = lighting(hit.axis, hit.sign);
  if (hit.box < 0) return ground(world.streets(), hit.p, world.seed(), fp) * light;
  const Box& b = world.box(hit, extra);
  const Vector3f& p = hit.p;
  // Face coordinates: along the face and up for walls, x-z for tops.
  const float u = hit.axis == 0 ? p.z() : p.x(), v = hit.axis == 1 ? p.z() : -p.y();
  Vector3f c;
  switch (b.material) {
    case Material::building:
      c = hit.axis == 1 ? Vector3f(0.35f, 0.33f, 0.32f) * vary(fbm(u, v, b.seed, 4, 4, fp), 0.3f)
                        : facade(b, hit.axis, p, fp);
      break;
    case Material::pole:
      c = Vector3f(0.42f, 0.44f, 0.47f) * vary(fbm(u, v, b.seed, 1, 3, fp), 0.25f) *
          (v < 0.8f && hit.axis != 1 ? 0.6f : 1.0f);
      break;
    case Material::trunk:
      c = Vector3f(0.33f, 0.24f, 0.15f) * vary(fbm(4 * u, v, b.seed, 1, 4, fp), 0.4f);
      break;
    case Material::crown: {
      const Vector3f leaf = jitter(Vector3f(0.2f, 0.38f, 0.14f), b.seed, 0.05f);
      c = leaf * vary(fbm(u, v, b.seed, 1.5f, 6, fp), 0.7f);
      break;
    }
    case Material::car:
      c = car(b, hit.axis, p, fp);
      break;
    case Material::crate:
    default: {
      const Vector3f base = jitter(kCars[hash(b.seed, 5) % kCars.size()], hash(b.seed, 6), 0.1f) * 0.8f;
      const float slats = hit.axis == 1 ? 0 : filtered_periodic_pulse(-p.y() + 10, 0.2f, 0, 0.03f, fp);
      c = mix(base * vary(fbm(u, v, b.seed, 0.8f, 3, fp), 0.2f), base * 0.5f, slats);
      break;
    }
  }
  return c * light;
}

Vector3f sky(const Vector3f& d, uint32_t seed) {
  const Vector3f n = d.normalized();
  const float e = -n.y();                            // elevation (y is down)
  if (e <= 0) return Vector3f(0.42f, 0.42f, 0.40f);  // ground beyond the drawing distance
  Vector3f c = mix(Vector3f(0.80f, 0.84f, 0.90f), Vector3f(0.30f, 0.50f, 0.82f), std::sqrt(e));
  const float k = 1 / std::max(e, 0.05f);
  const float cloud = smoothstep(0.5f, 0.75f, fbm(n.x() * k, n.z() * k, seed + 61, 3, 3, 0));
  return mix(c, Vector3f(0.95f, 0.95f, 0.96f), cloud * smoothstep(0.0f, 0.15f, e));
}

}  // namespace nb::synth
