#include "backend/place_recognition/loop_evaluation.h"

#include <set>

namespace nb::place {

LoopScores evaluate_loops(const std::vector<Loop>& loops, const std::vector<Pose>& T_world_cam,
                          const std::vector<LoopPair>& same, const std::vector<LoopPair>& opposite,
                          const LoopCriteria& c) {
  LoopScores s;
  std::set<int> found, found_opposite;  // later frames with a true detection of each kind
  for (const Loop& l : loops) {
    ++s.accepted;
    // A negative index casts to one past every trajectory: no loop.
    const LoopKind kind = classify_loop(T_world_cam, static_cast<size_t>(l.earlier), static_cast<size_t>(l.later), c);
    if (kind == LoopKind::none) {
      ++s.false_positives;
    } else {
      ++s.true_positives;
      (kind == LoopKind::same_direction ? found : found_opposite).insert(l.later);
    }
  }
  std::set<int> revisits, opposite_revisits;
  for (const LoopPair& p : same) revisits.insert(static_cast<int>(p.j));
  for (const LoopPair& p : opposite) opposite_revisits.insert(static_cast<int>(p.j));
  s.revisits = static_cast<int>(revisits.size());
  s.opposite_revisits = static_cast<int>(opposite_revisits.size());
  for (int j : revisits) s.revisits_found += found.count(j) > 0;
  for (int j : opposite_revisits) s.opposite_revisits_found += found_opposite.count(j) > 0;
  return s;
}

}  // namespace nb::place
