// Precision and recall of detected loops: true when the ground-truth cameras show the same place
// (nb/eval/loop_truth.h); recall over the revisit frames of ground-truth pairs (nb_synth's loops/).
#pragma once
#include <vector>

#include "backend/place_recognition/loop_detector.h"
#include "nb/eval/loop_truth.h"
#include "nb/geometry/se3.h"

namespace nb::place {

struct LoopScores {
  int accepted = 0, true_positives = 0, false_positives = 0;
  // Distinct later frames of the same-direction pairs, and those with a true same-direction detection;
  // the same for opposite-direction pairs and detections.
  int revisits = 0, revisits_found = 0;
  int opposite_revisits = 0, opposite_revisits_found = 0;
  double precision() const { return accepted ? double(true_positives) / accepted : 1.0; }
  double recall() const { return revisits ? double(revisits_found) / revisits : 0.0; }
  double opposite_recall() const {
    return opposite_revisits ? double(opposite_revisits_found) / opposite_revisits : 0.0;
  }
};

// True detections by `criteria` (nb/eval/loop_truth.h); recall over the later frames of the ground-truth pairs.
LoopScores evaluate_loops(const std::vector<Loop>& loops, const std::vector<Pose>& T_world_cam,
                          const std::vector<LoopPair>& same_direction, const std::vector<LoopPair>& opposite_direction,
                          const LoopCriteria& criteria = LoopCriteria::same_place());

}  // namespace nb::place
