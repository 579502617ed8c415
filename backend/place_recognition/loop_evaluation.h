// Precision and recall of detected loops: true when the ground-truth cameras are close (same or opposite
// direction); recall over the revisit frames of ground-truth pair files ("i j" a line, nb_synth's loops/).
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "backend/place_recognition/loop_detector.h"
#include "nb/geometry/se3.h"

namespace nb::place {

struct LoopTruthCriteria {
  double max_distance = 10;      // m between camera centres, same direction (views still overlap)
  double max_angle_deg = 45;     // between optical axes
  double opposite_max_distance = 8;
  double opposite_min_angle_deg = 135;
};

struct LoopScores {
  int accepted = 0, true_positives = 0, false_positives = 0;
  // Distinct later frames of the same-direction pairs, and those with a true same-direction detection;
  // the same for opposite-direction pairs and detections.
  int revisits = 0, revisits_found = 0;
  int opposite_revisits = 0, opposite_revisits_found = 0;
  double precision() const { return accepted ? double(true_positives) / accepted : 1.0; }
  double recall() const { return revisits ? double(revisits_found) / revisits : 0.0; }
  double opposite_recall() const { return opposite_revisits ? double(opposite_revisits_found) / opposite_revisits : 0.0; }
};

// "i j" a line; nb::Error naming the file and line otherwise. A missing file reads as no pairs when
// `optional` is set.
std::vector<std::pair<int, int>> read_loop_pair_file(const std::string& path, bool optional = false);

enum class LoopKind { none, same_direction, opposite_direction };
// Whether frames i and j (indices into T_world_cam) show the same place by the criteria, and how.
LoopKind classify_loop(const std::vector<Pose>& T_world_cam, int i, int j, const LoopTruthCriteria& c);
inline bool is_true_loop(const std::vector<Pose>& T_world_cam, int i, int j, const LoopTruthCriteria& c) {
  return classify_loop(T_world_cam, i, j, c) != LoopKind::none;
}

LoopScores evaluate_loops(const std::vector<Loop>& loops, const std::vector<Pose>& T_world_cam,
                          const std::vector<std::pair<int, int>>& same_direction,
                          const std::vector<std::pair<int, int>>& opposite_direction, const LoopTruthCriteria& c = {});

}  // namespace nb::place
