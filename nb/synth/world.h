// The synthetic town as geometry: axis-aligned boxes (buildings, poles, trees, parked cars, crates) on
// the ground plane y = 0 of the map frame (x east, y down, z north), with a 2-D uniform grid over x-z
// for ray casting.
#pragma once
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "nb/synth/street_grid.h"

namespace nb::synth {

enum class Material : uint8_t { building, pole, trunk, crown, car, crate };

struct Box {
  Eigen::Vector3f lo, hi;  // corners; y from -height (top) to 0 (ground) for objects standing on the ground
  Material material;
  uint32_t seed;  // per-object texture seed (a hash of the town seed and the object's place)
};

// What a ray hit: a box face or the ground (box < 0).
struct Hit {
  float t = 0;        // ray parameter: the point is o + t d
  Eigen::Vector3f p;  // point in the map frame
  int box = -1;       // index into World::boxes(), or -1 for the ground
  int axis = 1;       // axis of the face normal (0 x, 1 y, 2 z)
  float sign = -1;    // sign of the normal along that axis (ground: -1, i.e. up)
};

class World {
 public:
  // Generates the town for `seed` over the map region [x0, x1] x [z0, z1] (blocks outside are empty).
  World(uint64_t seed, double x0, double z0, double x1, double z1);

  const StreetGrid& streets() const { return streets_; }
  const std::vector<Box>& boxes() const { return boxes_; }
  uint32_t seed() const { return seed_; }

  // Nearest surface along o + t d for t in (0, t_max], with `extra` boxes (moving objects) tested too;
  // their indices in the hit continue after boxes(). False: nothing within t_max (sky).
  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_max, Hit& hit,
                 const std::vector<Box>* extra = nullptr) const;
  // The box a hit refers to (static or one of `extra`).
  const Box& box(const Hit& hit, const std::vector<Box>* extra = nullptr) const;

 private:
  void build_block(int i, int j);
  void build_street_furniture(double x0, double z0, double x1, double z1);
  void build_grid();
  void add(const Box& b) { boxes_.push_back(b); }

  uint32_t seed_;
  StreetGrid streets_;
  std::vector<Box> boxes_;
  // Grid: cells of kCell metres over [gx0, gx0 + nx kCell) x [gz0, gz0 + nz kCell).
  static constexpr float kCell = 4;
  float gx0_ = 0, gz0_ = 0, top_ = 0;  // top_: y of the highest box top
  int nx_ = 0, nz_ = 0;
  std::vector<uint32_t> cell_start_, cell_items_;  // CSR lists of box indices per cell
  std::vector<float> cell_top_;                    // y of the highest box top per cell
};

}  // namespace nb::synth
