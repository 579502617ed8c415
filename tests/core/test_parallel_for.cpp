// nb::parallel_for: each index once, nested loops, the thread cap, a body's exception reaching the caller,
// and results that do not depend on the thread count.
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"

namespace {

// OpenCV's pool at 2 threads whatever the machine, so the loops run in parallel; restored afterwards.
class ParallelFor : public testing::Test {
 protected:
  void SetUp() override { cv::setNumThreads(2); }
  void TearDown() override { cv::setNumThreads(previous_); }

 private:
  int previous_ = cv::getNumThreads();
};

TEST_F(ParallelFor, VisitsEveryIndexOnce) {
  for (int threads : {0, 1, 2}) {
    std::vector<std::atomic<int>> hits(1000);
    nb::parallel_for(
        hits.size(), [&](size_t i) { ++hits[i]; }, threads);
    for (size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i].load(), 1) << "index " << i << ", threads " << threads;
  }
  nb::parallel_for(0, [](size_t) { FAIL() << "no items"; });
}

TEST_F(ParallelFor, NestedLoopsRunEveryItem) {
  std::vector<std::atomic<int>> hits(8 * 50);
  nb::parallel_for(8, [&](size_t i) { nb::parallel_for(50, [&](size_t j) { ++hits[i * 50 + j]; }); });
  for (size_t k = 0; k < hits.size(); ++k) ASSERT_EQ(hits[k].load(), 1) << "item " << k;
}

TEST_F(ParallelFor, RunsAtMostThreadsItemsAtOnce) {
  for (int threads : {1, 2}) {
    std::atomic<int> running{0}, most{0};
    nb::parallel_for(
        64,
        [&](size_t) {
          const int now = ++running;
          int seen = most;
          while (now > seen && !most.compare_exchange_weak(seen, now)) {
          }
          volatile double sink = 0;
          for (int k = 0; k < 20000; ++k) sink = sink + k;  // long enough for the workers to overlap
          --running;
        },
        threads);
    EXPECT_LE(most.load(), threads);
  }
}

TEST_F(ParallelFor, BodyExceptionReachesTheCaller) {
  for (int threads : {1, 2}) {
    try {
      nb::parallel_for(
          100,
          [](size_t i) {
            if (i == 37) nb::fail("item ", i, " failed");
          },
          threads);
      FAIL() << "no exception with " << threads << " threads";
    } catch (const nb::Error& e) {  // the body's own type, not a wrapper
      EXPECT_STREQ(e.what(), "item 37 failed");
    }
  }
}

// Each item draws from its own seed into its own slot, as the renderer and the writers do.
std::vector<double> draws(int threads) {
  std::vector<double> out(500);
  nb::parallel_for(
      out.size(),
      [&](size_t i) {
        std::mt19937_64 rng(i);
        double sum = 0;
        for (int k = 0; k < 100; ++k) sum += std::uniform_real_distribution<double>(0, 1)(rng);
        out[i] = sum;
      },
      threads);
  return out;
}

TEST_F(ParallelFor, ResultDoesNotDependOnThreads) {
  const std::vector<double> one = draws(1);
  EXPECT_EQ(draws(2), one);
  cv::setNumThreads(1);  // the process-wide count run_app sets from --threads
  EXPECT_EQ(draws(0), one);
  cv::setNumThreads(2);
  EXPECT_EQ(draws(0), one);
}

}  // namespace
