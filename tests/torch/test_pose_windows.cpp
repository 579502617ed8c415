// The pose net's windows: every stride covers each consecutive frame pair and ends at the last frame.
#include <gtest/gtest.h>

#include "nb/base/error.h"
#include "nb/models/pose_windows.h"

namespace {

TEST(ConsecutiveWindows, EveryStrideCoversEachConsecutivePairAndEndsAtTheLastFrame) {
  for (const int N : {2, 3, 5})
    for (int stride = 1; stride < N; ++stride)
      for (const int n : {N, N + 1, 11, 12}) {
        const auto windows = nb::consecutive_windows(n, N, stride);
        std::vector<int> covered(static_cast<size_t>(n - 1), 0);
        for (const auto& w : windows) {
          ASSERT_EQ(static_cast<int>(w.size()), N);
          for (int k = 0; k + 1 < N; ++k) {
            ASSERT_EQ(w[static_cast<size_t>(k) + 1], w[static_cast<size_t>(k)] + 1);
            ++covered[static_cast<size_t>(w[static_cast<size_t>(k)])];
          }
        }
        EXPECT_EQ(windows.back().back(), n - 1) << "N " << N << ", stride " << stride << ", n " << n;
        for (int t = 0; t + 1 < n; ++t) EXPECT_GE(covered[static_cast<size_t>(t)], 1) << "pair " << t << " uncovered";
        // Stride 1 is every window; stride N-1 the fewest that cover every pair.
        const int expected = stride == 1 ? n - N + 1 : (n - 1 + N - 2) / (N - 1);
        if (stride == 1 || stride == N - 1) {
          EXPECT_EQ(static_cast<int>(windows.size()), expected) << n << " " << N;
        }
      }
  EXPECT_THROW(nb::consecutive_windows(10, 3, 3), nb::Error);
  EXPECT_THROW(nb::consecutive_windows(2, 3), nb::Error);
}

}  // namespace
