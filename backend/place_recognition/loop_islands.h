// Grouping of loop candidates into islands (runs of nearby frames, DBoW2's answer to a place seen in
// several consecutive frames) and the temporal consistency of the islands of consecutive queries.
#pragma once
#include <optional>
#include <vector>

namespace nb::place {

struct Candidate {
  int frame = 0;
  double score = 0;
};

struct Island {
  int first = 0, last = 0;  // frame range
  int best = 0;             // frame of the highest score
  double best_score = 0, total = 0;
  int size = 0;
};

// Islands of candidates whose frames are at most `gap` apart, keeping those with >= min_size members,
// in increasing frame order.
std::vector<Island> group_islands(std::vector<Candidate> candidates, int gap, int min_size);
// The island with the highest total score, if any.
std::optional<Island> best_island(const std::vector<Island>& islands);

// Counts consecutive queries whose islands agree: a query at most max_query_gap frames after the previous
// one that had an island, with an island at most max_island_distance frames from (or overlapping) that one.
class TemporalConsistency {
 public:
  TemporalConsistency(int max_query_gap, int max_island_distance)
      : max_query_gap_(max_query_gap), max_island_distance_(max_island_distance) {}
  // Records the island of the query at `frame` and returns the length of the consistent run (>= 1).
  int update(int frame, const Island& island);
  // Whether `island` at `frame` would continue the run.
  bool agrees(int frame, const Island& island) const;
  // Starts over (after an accepted loop, so that one revisit is not accepted again and again).
  void reset() { last_.reset(), count_ = 0; }

 private:
  int max_query_gap_, max_island_distance_;
  std::optional<Island> last_;
  int last_frame_ = 0;
  int count_ = 0;
};

}  // namespace nb::place
