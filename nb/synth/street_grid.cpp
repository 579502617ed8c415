#include "nb/synth/street_grid.h"

#include <cmath>

#include "nb/synth/noise.h"

namespace nb::synth {

StreetGrid::StreetGrid(uint64_t seed) : seed_(hash(fold_seed(seed), 0x57)) {
  for (int axis = 0; axis < 2; ++axis)
    for (int i = -kTable; i < kTable; ++i) table_[axis].push_back(compute_street(axis, i));
}

double StreetGrid::compute_street(int axis, int i) const {
  return i * kPitch + uniform(hash(seed_, axis, i), -kJitter, kJitter);
}

double StreetGrid::street(int axis, int i) const {
  return i >= -kTable && i < kTable ? table_[axis][static_cast<size_t>(i + kTable)] : compute_street(axis, i);
}
double StreetGrid::street_x(int i) const { return street(0, i); }
double StreetGrid::street_z(int j) const { return street(1, j); }

int StreetGrid::nearest(int axis, double v) const {
  const int i = static_cast<int>(std::lround(v / kPitch));
  int best = i;
  for (int k = i - 1; k <= i + 1; ++k)
    if (std::abs(street(axis, k) - v) < std::abs(street(axis, best) - v)) best = k;
  return best;
}
int StreetGrid::nearest_x(double x) const { return nearest(0, x); }
int StreetGrid::nearest_z(double z) const { return nearest(1, z); }

GroundInfo StreetGrid::ground(double x, double z) const {
  const double sx = street_x(nearest_x(x)), sz = street_z(nearest_z(z));
  const double dx = x - sx, dz = z - sz;  // offsets from the nearest along-z and along-x streets
  const bool on_x = std::abs(dx) < kRoadHalf, on_z = std::abs(dz) < kRoadHalf;
  GroundInfo g;
  if (on_x && on_z) {
    g.kind = GroundKind::crossing;
    g.across = static_cast<float>(dx);
    g.along = static_cast<float>(dz);
    return g;
  }
  // The street this point belongs to: the nearer centre line.
  g.street_along_z = std::abs(dx) < std::abs(dz);
  g.across = static_cast<float>(g.street_along_z ? dx : dz);
  g.along = static_cast<float>(g.street_along_z ? z : x);
  g.to_crossing = static_cast<float>((g.street_along_z ? std::abs(dz) : std::abs(dx)) - kRoadHalf);
  const double a = std::abs(g.across);
  g.kind = a < kRoadHalf ? GroundKind::road : a < kRoadHalf + kPavement ? GroundKind::pavement : GroundKind::interior;
  return g;
}

}  // namespace nb::synth
