// What a true loop closure is: two frames whose cameras are close and look the same way (or, revisited in
// the other direction, opposite ways); the pairs of a trajectory that are, and their files ("i j" a line,
// i the earlier frame: nb_synth's loops/XX.txt and loops/XX_opposite.txt).
#pragma once
#include <string>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb {

// The defaults are the ground truth of revisits (ground_truth()); same_place() judges detections.
struct LoopCriteria {
  int min_gap = 50;                  // frames: |j - i| >= min_gap (and >= 1)
  double max_distance = 3;           // m between camera centres, same direction
  double max_angle_deg = 30;         // between optical axes, same direction
  double opposite_max_distance = 5;  // opposite direction: the car is in the other lane, 2 x 1.5 m aside
  double opposite_min_angle_deg = 150;

  // The revisits a detector should find (nb_synth's loops/ files, the frames that recall counts): strict,
  // so that every pair shows the same view. 50 frames (5 s at 10 Hz) keep a slow or stopped car from
  // revisiting its own recent past.
  static LoopCriteria ground_truth() { return {}; }
  // Whether a detected loop is right (precision): looser, since a detection one or two frames off the
  // ground-truth pair still joins overlapping views (10 m, 45 deg; opposite 8 m, 135 deg) and gives a
  // usable constraint. No gap: the detector excludes recent frames itself.
  static LoopCriteria same_place();
};

struct LoopPair {
  size_t i = 0, j = 0;
  bool operator==(const LoopPair& o) const { return i == o.i && j == o.j; }
};

enum class LoopKind { none, same_direction, opposite_direction };
// Whether frames i and j of T_world_cam (poses in any world frame) show the same place by the criteria,
// and how; same direction is tested first. Frames outside the trajectory are no loop.
LoopKind classify_loop(const std::vector<Pose>& T_world_cam, size_t i, size_t j, const LoopCriteria& criteria);

// All same-direction pairs i < j by the criteria (opposite-direction ones when `opposite` is set), sorted by
// j, then i.
std::vector<LoopPair> find_loop_pairs(const std::vector<Pose>& T_world_cam,
                                      const LoopCriteria& criteria = LoopCriteria::ground_truth(),
                                      bool opposite = false);

// Pair files, written atomically. Reading: nb::Error naming the file and line unless every line is two
// frame indices 0 <= i < j; a missing file reads as no pairs when `optional` is set.
void write_loop_pairs(const std::string& path, const std::vector<LoopPair>& pairs);
std::vector<LoopPair> read_loop_pairs(const std::string& path, bool optional = false);

}  // namespace nb
