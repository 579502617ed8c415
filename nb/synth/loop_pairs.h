// Ground-truth loop closures of a trajectory: frame pairs (i, j), i earlier, whose camera centres are
// close and whose viewing directions agree (or, for opposite-direction revisits, are reversed).
#pragma once
#include <string>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb::synth {

struct LoopCriteria {
  int min_gap = 50;             // frames: j - i >= min_gap
  double max_distance = 3;      // m between camera centres (same-direction revisits)
  double max_angle_deg = 30;    // between optical axes (same direction)
  // Opposite-direction revisits: the car is in the other lane, 2 x 1.5 m to the side.
  double opposite_max_distance = 5;
  double opposite_min_angle_deg = 150;
};

struct LoopPair {
  size_t i = 0, j = 0;
  bool operator==(const LoopPair& o) const { return i == o.i && j == o.j; }
};

// All pairs meeting the criteria; `opposite` selects opposite-direction revisits instead.
// Poses are T_world_cam in any world frame. Sorted by j, then i.
std::vector<LoopPair> find_loop_pairs(const std::vector<Pose>& T_world_cam, const LoopCriteria& criteria = {},
                                      bool opposite = false);
// Files of one "i j" a line (written atomically); errors name the file and line.
void write_loop_pairs(const std::string& path, const std::vector<LoopPair>& pairs);
std::vector<LoopPair> read_loop_pairs(const std::string& path);

}  // namespace nb::synth
