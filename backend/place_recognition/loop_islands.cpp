#include "backend/place_recognition/loop_islands.h"

#include <algorithm>

namespace nb::place {

std::vector<Island> group_islands(std::vector<Candidate> candidates, int gap, int min_size) {
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.frame < b.frame; });
  std::vector<Island> out;
  for (size_t i = 0; i < candidates.size();) {
    Island isl;
    isl.first = candidates[i].frame;
    size_t j = i;
    for (; j < candidates.size() && (j == i || candidates[j].frame - candidates[j - 1].frame <= gap); ++j) {
      isl.last = candidates[j].frame;
      isl.total += candidates[j].score;
      ++isl.size;
      if (isl.size == 1 || candidates[j].score > isl.best_score)
        isl.best_score = candidates[j].score, isl.best = candidates[j].frame;
    }
    if (isl.size >= min_size) out.push_back(isl);
    i = j;
  }
  return out;
}

std::optional<Island> best_island(const std::vector<Island>& islands) {
  if (islands.empty()) return std::nullopt;
  return *std::max_element(islands.begin(), islands.end(),
                           [](const Island& a, const Island& b) { return a.total < b.total; });
}

bool TemporalConsistency::agrees(int frame, const Island& island) const {
  if (!last_ || frame - last_frame_ > max_query_gap_) return false;
  const int distance = std::max(island.first - last_->last, last_->first - island.last);  // <= 0: overlap
  return distance <= max_island_distance_;
}

int TemporalConsistency::update(int frame, const Island& island) {
  count_ = agrees(frame, island) ? count_ + 1 : 1;
  last_ = island;
  last_frame_ = frame;
  return count_;
}

}  // namespace nb::place
