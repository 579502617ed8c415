// ORB matching over all feature pairs (learned place recognition's geometric check) on a known answer.
#include <gtest/gtest.h>

#include <random>

#include "backend/place_recognition/geometric_check.h"

namespace nb::place {
namespace {

TEST(GeometricCheck, BruteForceMatchingRecoversAPermutationAndDropsAmbiguousFeatures) {
  std::mt19937_64 rng(3);
  std::vector<Descriptor> a(60);
  for (auto& d : a)
    for (auto& w : d.bits) w = rng();
  // b: a's features in another order, each with 10 of its 256 bits flipped, and a second copy of a[0]'s twin:
  // a[0] then has two equally close candidates, which Lowe's test must drop.
  std::vector<uint32_t> order(a.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = (i * 37 + 11) % 60;
  std::vector<Descriptor> b(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    b[order[i]] = a[i];
    for (int k = 0; k < 10; ++k) b[order[i]].bits[k % 4] ^= uint64_t{1} << (k * 7 % 64);
  }
  b.push_back(b[order[0]]);
  const std::vector<Match> matches = match_brute_force(a, b, 50, 0.8);
  EXPECT_EQ(matches.size(), 59u);
  for (const Match& m : matches) {
    EXPECT_NE(m.a, 0u);
    EXPECT_EQ(m.b, order[m.a]) << "feature " << m.a;
    EXPECT_EQ(m.distance, 10);
  }
}

}  // namespace
}  // namespace nb::place
