// Island grouping of loop candidates and the temporal consistency count, on hand-made candidate lists.
#include <gtest/gtest.h>

#include "backend/place_recognition/loop_islands.h"

namespace nb::place {
namespace {

TEST(LoopIslands, GroupsRunsWithinTheGap) {
  // Frames 10, 12, 15 are within gap 3 of their neighbour; 30 and 31 form a second island; 50 a third.
  const std::vector<Candidate> c = {{31, 0.5}, {10, 0.4}, {50, 0.9}, {12, 0.7}, {15, 0.3}, {30, 0.2}};
  const std::vector<Island> islands = group_islands(c, 3, 1);
  ASSERT_EQ(islands.size(), 3u);
  EXPECT_EQ(islands[0].first, 10);
  EXPECT_EQ(islands[0].last, 15);
  EXPECT_EQ(islands[0].best, 12);
  EXPECT_EQ(islands[0].size, 3);
  EXPECT_NEAR(islands[0].total, 1.4, 1e-12);
  EXPECT_EQ(islands[1].first, 30);
  EXPECT_EQ(islands[1].best, 31);
  EXPECT_NEAR(best_island(islands)->total, 1.4, 1e-12);  // the sum decides, not the single best 0.9
  EXPECT_EQ(group_islands(c, 3, 2).size(), 2u);          // the lone frame 50 is dropped
  EXPECT_EQ(group_islands(c, 0, 1).size(), 6u);
  EXPECT_FALSE(best_island({}).has_value());
}

TEST(LoopIslands, ConsistencyCountsAgreeingConsecutiveQueries) {
  TemporalConsistency tc(2, 3);
  const auto island = [](int first, int last) {
    Island i;
    i.first = first, i.last = last, i.best = first;
    return i;
  };
  // A revisit: query frames 200.. match frames 20.. moving forward with the car.
  for (int k = 0; k < 8; ++k) EXPECT_EQ(tc.update(200 + k, island(20 + k, 22 + k)), k + 1);
  // A jump to an unrelated place restarts the run.
  EXPECT_EQ(tc.update(208, island(90, 91)), 1);
  EXPECT_EQ(tc.update(209, island(93, 94)), 2);   // 2 frames after the last island: still agrees (<= 3)
  EXPECT_EQ(tc.update(212, island(94, 95)), 1);   // 3 frames after the last query: too long a gap (> 2)
  EXPECT_EQ(tc.update(213, island(99, 100)), 1);  // 4 frames past the last island (> 3)
}

}  // namespace
}  // namespace nb::place
