#include "nb/synth/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "nb/synth/noise.h"

namespace nb::synth {
namespace {

using Eigen::Vector3f;
constexpr float kRoadHalf = static_cast<float>(StreetGrid::kRoadHalf);
constexpr float kPavement = static_cast<float>(StreetGrid::kPavement);

Box make_box(float x0, float x1, float y_top, float y_bottom, float z0, float z1, Material m, uint32_t seed) {
  return {Vector3f(std::min(x0, x1), y_top, std::min(z0, z1)), Vector3f(std::max(x0, x1), y_bottom, std::max(z0, z1)),
          m, seed};
}

// Slab test, branch-free; on a hit closer than `best` (and in front of the origin) updates best, axis
// and sign. Origins inside a box see nothing of it.
inline bool hit_box(const Box& b, const Vector3f& o, const Vector3f& inv, float& best, int& axis, float& sign) {
  const float x0 = (b.lo.x() - o.x()) * inv.x(), x1 = (b.hi.x() - o.x()) * inv.x();
  const float y0 = (b.lo.y() - o.y()) * inv.y(), y1 = (b.hi.y() - o.y()) * inv.y();
  const float z0 = (b.lo.z() - o.z()) * inv.z(), z1 = (b.hi.z() - o.z()) * inv.z();
  const float nx = std::min(x0, x1), ny = std::min(y0, y1), nz = std::min(z0, z1);
  const float tmin = std::max(nx, std::max(ny, nz));
  const float tmax = std::min(std::min(std::max(x0, x1), std::max(y0, y1)), std::min(std::max(z0, z1), best));
  if (!(tmin <= tmax && tmin > 0)) return false;
  best = tmin;
  axis = tmin == nx ? 0 : tmin == ny ? 1 : 2;
  sign = inv[axis] > 0 ? -1.0f : 1.0f;
  return true;
}

}  // namespace

World::World(uint64_t seed, double x0, double z0, double x1, double z1) : seed_(fold_seed(seed)), streets_(seed) {
  const int i0 = streets_.nearest_x(x0) - 1, i1 = streets_.nearest_x(x1) + 1;
  const int j0 = streets_.nearest_z(z0) - 1, j1 = streets_.nearest_z(z1) + 1;
  for (int i = i0; i < i1; ++i)
    for (int j = j0; j < j1; ++j) build_block(i, j);
  build_street_furniture(streets_.street_x(i0), streets_.street_z(j0), streets_.street_x(i1), streets_.street_z(j1));
  build_grid();
}

const Box& World::box(const Hit& hit, const std::vector<Box>* extra) const {
  const size_t k = static_cast<size_t>(hit.box);
  return k < boxes_.size() ? boxes_[k] : (*extra)[k - boxes_.size()];
}

// A block between streets i, i+1 (along z) and j, j+1 (along x): a ring of buildings on lots along its
// edges, or now and then a park with trees.
void World::build_block(int i, int j) {
  const float inset = kRoadHalf + kPavement;
  const float bx0 = static_cast<float>(streets_.street_x(i)) + inset,
              bx1 = static_cast<float>(streets_.street_x(i + 1)) - inset;
  const float bz0 = static_cast<float>(streets_.street_z(j)) + inset,
              bz1 = static_cast<float>(streets_.street_z(j + 1)) - inset;
  const uint32_t h = hash(seed_, 101, i, j);
  if (unit(hash(h, 1)) < 0.08f) {  // park: a few trees
    for (int k = 0; k < 10; ++k) {
      const float x = uniform(hash(h, 2, k), bx0 + 3, bx1 - 3), z = uniform(hash(h, 3, k), bz0 + 3, bz1 - 3);
      const float r = uniform(hash(h, 4, k), 1.5f, 2.8f), top = -uniform(hash(h, 5, k), 5, 9);
      add(make_box(x - 0.2f, x + 0.2f, -3, 0, z - 0.2f, z + 0.2f, Material::trunk, hash(h, 6, k)));
      add(make_box(x - r, x + r, top, -2.6f, z - r, z + r, Material::crown, hash(h, 7, k)));
    }
    return;
  }
  // Lot boundaries: 2-4 lots a side with random widths.
  auto splits = [&](float a, float b, uint32_t s) {
    const int n = 2 + static_cast<int>(unit(hash(s, 0)) * 3);
    std::vector<float> w(n), cuts{a};
    float sum = 0;
    for (int k = 0; k < n; ++k) sum += (w[k] = uniform(hash(s, 1, k), 0.6f, 1.4f));
    for (int k = 0; k < n; ++k) cuts.push_back(cuts.back() + (b - a) * w[k] / sum);
    return cuts;
  };
  const std::vector<float> xs = splits(bx0, bx1, hash(h, 10)), zs = splits(bz0, bz1, hash(h, 11));
  const int nx = static_cast<int>(xs.size()) - 1, nz = static_cast<int>(zs.size()) - 1;
  for (int a = 0; a < nx; ++a) {
    for (int c = 0; c < nz; ++c) {
      if (a != 0 && a != nx - 1 && c != 0 && c != nz - 1) continue;  // inner lots cannot be seen
      const uint32_t lot = hash(h, 20, a, c);
      if (unit(hash(lot, 1)) < 0.08f) continue;  // an empty lot
      // Street sides are on the building line (sometimes set back); sides facing neighbours get gaps.
      auto side = [&](bool street, uint32_t s) {
        return street ? (unit(hash(s, 1)) < 0.25f ? uniform(hash(s, 2), 0.5f, 2.0f) : 0.0f)
                      : (unit(hash(s, 1)) < 0.3f ? uniform(hash(s, 2), 0.5f, 3.0f) : 0.0f);
      };
      const float x0 = xs[a] + side(a == 0, hash(lot, 3)), x1 = xs[a + 1] - side(a == nx - 1, hash(lot, 4));
      const float z0 = zs[c] + side(c == 0, hash(lot, 5)), z1 = zs[c + 1] - side(c == nz - 1, hash(lot, 6));
      const float height = unit(hash(lot, 7)) < 0.15f ? uniform(hash(lot, 8), 18, 32) : uniform(hash(lot, 8), 5, 18);
      add(make_box(x0, x1, -height, 0, z0, z1, Material::building, hash(lot, 9)));
    }
  }
}

// Along every street segment: lamp posts and trees on the pavements, crates near the buildings,
// parked cars in the parking strips.
void World::build_street_furniture(double x0, double z0, double x1, double z1) {
  for (int along_z = 0; along_z < 2; ++along_z) {
    const int n_streets_lo = along_z ? streets_.nearest_x(x0) : streets_.nearest_z(z0);
    const int n_streets_hi = along_z ? streets_.nearest_x(x1) : streets_.nearest_z(z1);
    const int m_lo = along_z ? streets_.nearest_z(z0) : streets_.nearest_x(x0);
    const int m_hi = along_z ? streets_.nearest_z(z1) : streets_.nearest_x(x1);
    for (int s = n_streets_lo; s <= n_streets_hi; ++s) {
      const float centre = static_cast<float>(along_z ? streets_.street_x(s) : streets_.street_z(s));
      for (int m = m_lo; m < m_hi; ++m) {
        const float a0 = static_cast<float>(along_z ? streets_.street_z(m) : streets_.street_x(m)) + kRoadHalf;
        const float a1 = static_cast<float>(along_z ? streets_.street_z(m + 1) : streets_.street_x(m + 1)) - kRoadHalf;
        for (int side = -1; side <= 1; side += 2) {
          const uint32_t h = hash(seed_, 200 + along_z, s * 4 + side, m);
          // (across, along) to a box; `w` across, `l` along.
          auto place = [&](float across, float along, float w, float l, float top, float bottom, Material mat,
                           uint32_t sd) {
            const float c = centre + side * across;
            if (along_z)
              add(make_box(c - w / 2, c + w / 2, top, bottom, along - l / 2, along + l / 2, mat, sd));
            else
              add(make_box(along - l / 2, along + l / 2, top, bottom, c - w / 2, c + w / 2, mat, sd));
          };
          const float lamp_gap = uniform(hash(h, 1), 20, 32);
          int k = 0;
          for (float a = a0 + uniform(hash(h, 2), 2, 10); a < a1 - 2; a += lamp_gap, ++k) {
            const uint32_t hp = hash(h, 3, k);
            place(kRoadHalf + 0.4f, a, 0.18f, 0.18f, -6.5f, 0, Material::pole, hp);
            place(kRoadHalf - 0.2f, a, 1.0f, 0.25f, -6.5f, -6.3f, Material::pole, hp);  // the lamp arm
          }
          k = 0;
          for (float a = a0 + uniform(hash(h, 4), 5, 14); a < a1 - 4; a += uniform(hash(h, 5, k), 9, 20), ++k) {
            const uint32_t ht = hash(h, 6, k);
            const float r = uniform(hash(ht, 1), 1.0f, 1.6f), top = -uniform(hash(ht, 2), 4.5f, 7.5f);
            place(kRoadHalf + 1.9f, a, 0.3f, 0.3f, -2.8f, 0, Material::trunk, ht);
            place(kRoadHalf + 1.9f, a, 2 * r, 2 * r, top, -2.6f, Material::crown, hash(ht, 3));
          }
          k = 0;
          for (float a = a0 + uniform(hash(h, 7), 1, 8); a < a1 - 2; a += uniform(hash(h, 8, k), 6, 25), ++k) {
            const uint32_t hc = hash(h, 9, k);
            const float w = uniform(hash(hc, 1), 0.5f, 1.2f), l = uniform(hash(hc, 2), 0.5f, 1.6f);
            place(kRoadHalf + kPavement - 0.1f - w / 2, a, w, l, -uniform(hash(hc, 3), 0.6f, 1.4f), 0, Material::crate,
                  hc);
          }
          k = 0;
          for (float a = a0 + 6; a < a1 - 9; a += 6.0f, ++k) {
            const uint32_t hc = hash(h, 10, k);
            if (unit(hc) > 0.35f) continue;
            const float l = uniform(hash(hc, 1), 3.8f, 4.6f), height = uniform(hash(hc, 2), 1.4f, 1.7f);
            place(4.0f, a + 3, 1.75f, l, -height, -0.15f, Material::car, hc);
          }
        }
      }
    }
  }
}

void World::build_grid() {
  if (boxes_.empty()) return;
  float xmin = std::numeric_limits<float>::max(), zmin = xmin, xmax = -xmin, zmax = -xmin;
  for (const Box& b : boxes_) {
    xmin = std::min(xmin, b.lo.x());
    zmin = std::min(zmin, b.lo.z());
    xmax = std::max(xmax, b.hi.x());
    zmax = std::max(zmax, b.hi.z());
  }
  for (const Box& b : boxes_) top_ = std::min(top_, b.lo.y());
  gx0_ = xmin;
  gz0_ = zmin;
  nx_ = static_cast<int>(std::ceil((xmax - xmin) / kCell)) + 1;
  nz_ = static_cast<int>(std::ceil((zmax - zmin) / kCell)) + 1;
  std::vector<uint32_t> count(static_cast<size_t>(nx_) * nz_ + 1, 0);
  auto cells = [&](const Box& b, auto&& visit) {
    const int cx0 = static_cast<int>((b.lo.x() - gx0_) / kCell), cx1 = static_cast<int>((b.hi.x() - gx0_) / kCell);
    const int cz0 = static_cast<int>((b.lo.z() - gz0_) / kCell), cz1 = static_cast<int>((b.hi.z() - gz0_) / kCell);
    for (int cz = cz0; cz <= cz1; ++cz)
      for (int cx = cx0; cx <= cx1; ++cx) visit(static_cast<size_t>(cz) * nx_ + cx);
  };
  cell_top_.assign(static_cast<size_t>(nx_) * nz_, 0.0f);
  for (const Box& b : boxes_)
    cells(b, [&](size_t c) {
      ++count[c + 1];
      cell_top_[c] = std::min(cell_top_[c], b.lo.y());
    });
  for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  cell_start_ = count;
  cell_items_.resize(count.back());
  for (uint32_t k = 0; k < boxes_.size(); ++k) cells(boxes_[k], [&](size_t c) { cell_items_[count[c]++] = k; });
}

bool World::intersect(const Vector3f& o, const Vector3f& d_in, float t_max, Hit& hit,
                      const std::vector<Box>* extra) const {
  Vector3f d = d_in;
  for (int a = 0; a < 3; ++a)
    if (std::abs(d[a]) < 1e-9f) d[a] = 1e-9f;
  const Vector3f inv = d.cwiseInverse();
  float best = t_max;
  int best_box = -2, axis = 1;
  float sign = -1;
  if (d.y() > 0) {
    const float tg = -o.y() * inv.y();
    if (tg > 0 && tg < best) {
      best = tg;
      best_box = -1;
    }
  }
  if (nx_ > 0) {
    // Clip the ray to the grid's x-z rectangle, then walk its cells in order.
    float ta = 0, tb = best;
    const float gx1 = gx0_ + nx_ * kCell, gz1 = gz0_ + nz_ * kCell;
    for (int a : {0, 2}) {
      const float lo = a == 0 ? gx0_ : gz0_, hi = a == 0 ? gx1 : gz1;
      float t0 = (lo - o[a]) * inv[a], t1 = (hi - o[a]) * inv[a];
      if (t0 > t1) std::swap(t0, t1);
      ta = std::max(ta, t0);
      tb = std::min(tb, t1);
    }
    // A rising ray is done once it is above the tallest box (most sky pixels stop here, not at t_max).
    if (d.y() < 0) tb = std::min(tb, (top_ - o.y()) * inv.y());
    if (ta <= tb) {
      const float px = o.x() + d.x() * ta, pz = o.z() + d.z() * ta;
      int ix = std::clamp(static_cast<int>((px - gx0_) / kCell), 0, nx_ - 1);
      int iz = std::clamp(static_cast<int>((pz - gz0_) / kCell), 0, nz_ - 1);
      const int sx = d.x() > 0 ? 1 : -1, sz = d.z() > 0 ? 1 : -1;
      const float dtx = kCell * std::abs(inv.x()), dtz = kCell * std::abs(inv.z());
      float tx = (gx0_ + (ix + (sx > 0)) * kCell - o.x()) * inv.x();
      float tz = (gz0_ + (iz + (sz > 0)) * kCell - o.z()) * inv.z();
      float t_enter = ta;
      while (true) {
        const size_t c = static_cast<size_t>(iz) * nx_ + ix;
        const float t_exit = std::min(tx, tz);
        // Skip the cell's boxes when the ray passes above all of them (y is down: above = smaller y).
        if (std::max(o.y() + d.y() * t_enter, o.y() + d.y() * std::min(t_exit, best)) >= cell_top_[c]) {
          for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
            const uint32_t b = cell_items_[k];
            if (hit_box(boxes_[b], o, inv, best, axis, sign)) best_box = static_cast<int>(b);
          }
        }
        t_enter = t_exit;
        if (best <= t_exit || t_exit > tb) break;
        if (tx < tz) {
          ix += sx;
          tx += dtx;
          if (ix < 0 || ix >= nx_) break;
        } else {
          iz += sz;
          tz += dtz;
          if (iz < 0 || iz >= nz_) break;
        }
      }
    }
  }
  if (extra) {
    for (size_t k = 0; k < extra->size(); ++k)
      if (hit_box((*extra)[k], o, inv, best, axis, sign)) best_box = static_cast<int>(boxes_.size() + k);
  }
  if (best_box == -2) return false;
  hit.t = best;
  hit.p = o + d * best;
  hit.box = best_box;
  if (best_box == -1) {
    hit.axis = 1;
    hit.sign = -1;
  } else {
    hit.axis = axis;
    hit.sign = sign;
  }
  return true;
}

}  // namespace nb::synth
