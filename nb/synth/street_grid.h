// The road network of the synthetic town: an endless grid of streets along x and z (map frame, y down)
// whose positions are jittered from a seed, so blocks have varied sizes. Road and pavement widths, and
// what kind of ground lies at a point (road, crossing, pavement, block interior).
#pragma once
#include <cstdint>
#include <vector>

namespace nb::synth {

enum class GroundKind { road, crossing, pavement, interior };

struct GroundInfo {
  GroundKind kind;
  // road: `across` is the signed offset from the street's centre line and `along` the coordinate along
  // it; `to_crossing` is the distance along the street to the nearest crossing's edge.
  float across = 0, along = 0, to_crossing = 0;
  bool street_along_z = false;  // the street's direction (for road and pavement)
};

class StreetGrid {
 public:
  static constexpr double kPitch = 55;        // mean distance between parallel streets (m)
  static constexpr double kJitter = 8;        // street positions vary by up to this (m)
  static constexpr double kRoadHalf = 5;      // half the road width: 2 lanes of 3 m + 2 m parking strips
  static constexpr double kPavement = 3;      // pavement width beyond the road edge
  static constexpr double kLaneOffset = 1.5;  // cars drive this far right of the centre line

  explicit StreetGrid(uint64_t seed);
  // x of the i-th street running along z, z of the j-th street running along x.
  double street_x(int i) const;
  double street_z(int j) const;
  // Index of the street nearest to coordinate x (along-z streets) or z (along-x streets).
  int nearest_x(double x) const;
  int nearest_z(double z) const;
  GroundInfo ground(double x, double z) const;
  uint32_t seed() const { return seed_; }

 private:
  double street(int axis, int i) const;
  double compute_street(int axis, int i) const;
  int nearest(int axis, double v) const;
  uint32_t seed_;
  // Street positions for |i| < kTable, looked up by every ground sample.
  static constexpr int kTable = 512;
  std::vector<double> table_[2];
};

}  // namespace nb::synth
