// The learned place recognition's nearest neighbours against an independent double-precision computation of
// the standardised cosine, the id limit, and refused descriptors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "backend/place_recognition/descriptor_index.h"
#include "nb/base/error.h"

namespace nb::place {
namespace {

std::vector<std::vector<float>> random_descriptors(size_t n, size_t dim, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);  // non-negative, as pooled ReLU activations
  std::vector<std::vector<float>> out(n, std::vector<float>(dim));
  for (auto& v : out)
    for (float& x : v) x = u(rng);
  return out;
}

std::vector<double> unit(const std::vector<float>& v) {
  double n = 0;
  for (float x : v) n += double(x) * x;
  std::vector<double> u;
  for (float x : v) u.push_back(x / std::sqrt(n));
  return u;
}

// Cosine of query and entry after each dimension is standardised over all entries (two passes, doubles).
double standardised_cosine(const std::vector<std::vector<float>>& entries, const std::vector<float>& query,
                           size_t entry) {
  const size_t n = entries.size(), D = query.size();
  std::vector<std::vector<double>> u;
  for (const auto& e : entries) u.push_back(unit(e));
  const std::vector<double> q = unit(query);
  double dot = 0, ee = 0, qq = 0;
  for (size_t k = 0; k < D; ++k) {
    double mean = 0, var = 0;
    for (size_t i = 0; i < n; ++i) mean += u[i][k] / n;
    for (size_t i = 0; i < n; ++i) var += (u[i][k] - mean) * (u[i][k] - mean) / n;
    const double ze = (u[entry][k] - mean) / std::sqrt(var), zq = (q[k] - mean) / std::sqrt(var);
    dot += ze * zq, ee += ze * ze, qq += zq * zq;
  }
  return dot / std::sqrt(ee * qq);
}

TEST(DescriptorIndex, RanksByTheStandardisedCosineWithinTheIdLimit) {
  const auto entries = random_descriptors(40, 24, 1);
  DescriptorIndex index(24);
  for (size_t i = 0; i < entries.size(); ++i) EXPECT_EQ(index.add(entries[i]), i);
  EXPECT_EQ(index.size(), 40u);
  // A query near entry 17: that entry first, every score as the independent computation.
  std::vector<float> query = entries[17];
  for (size_t k = 0; k < query.size(); k += 3) query[k] += 0.05f;
  const std::vector<QueryResult> all = index.query(query, 100);
  ASSERT_EQ(all.size(), 40u);
  EXPECT_EQ(all.front().id, 17u);
  for (size_t r = 0; r < all.size(); ++r) {
    EXPECT_NEAR(all[r].score, standardised_cosine(entries, query, all[r].id), 1e-5) << "entry " << all[r].id;
    if (r > 0) {
      EXPECT_GE(all[r - 1].score, all[r].score);
    }
  }
  // Scaled descriptors are the same descriptors.
  std::vector<float> scaled = query;
  for (float& x : scaled) x *= 7;
  EXPECT_NEAR(index.query(scaled, 1).front().score, all.front().score, 1e-5);
  // Only ids up to max_id, at most max_results of them: the full ranking's first five among ids 0-10 (the
  // standardisation is over every stored entry either way).
  std::vector<QueryResult> expected;
  for (const QueryResult& r : all)
    if (r.id <= 10 && expected.size() < 5) expected.push_back(r);
  const std::vector<QueryResult> early = index.query(query, 5, 10);
  ASSERT_EQ(early.size(), 5u);
  for (size_t r = 0; r < early.size(); ++r) {
    EXPECT_EQ(early[r].id, expected[r].id);
    EXPECT_DOUBLE_EQ(early[r].score, expected[r].score);
  }
}

TEST(DescriptorIndex, RefusesDescriptorsOfTheWrongSizeZeroOrNotFinite) {
  DescriptorIndex index(4);
  EXPECT_THROW(index.add({1, 2, 3}), nb::Error);
  EXPECT_THROW(index.add({0, 0, 0, 0}), nb::Error);
  EXPECT_THROW(index.add({1, NAN, 0, 0}), nb::Error);
  EXPECT_THROW(DescriptorIndex(0), nb::Error);
  EXPECT_TRUE(index.query({1, 0, 0, 0}, 3).empty());
}

}  // namespace
}  // namespace nb::place
