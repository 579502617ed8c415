// Bag-of-words similarity scores against their dense textbook definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "backend/place_recognition/bow_vector.h"
#include "nb/base/error.h"

namespace nb::place {
namespace {

// A random sparse vector over `dim` words, normalised for `scoring`, and its dense copy.
BowVector random_bow(int dim, double fill, Scoring scoring, std::mt19937& rng, std::vector<double>& dense) {
  std::uniform_real_distribution<double> u(0, 1);
  BowVector v;
  for (int w = 0; w < dim; ++w)
    if (u(rng) < fill) v.entries.push_back({static_cast<WordId>(w), 0.1 + u(rng)});
  normalise(v, norm_for(scoring));
  dense.assign(static_cast<size_t>(dim), 0.0);
  for (const auto& [w, x] : v.entries) dense[w] = x;
  return v;
}

double dense_score(const std::vector<double>& a, const std::vector<double>& b, Scoring s) {
  double acc = 0;
  const double eps = std::numeric_limits<double>::epsilon();
  for (size_t i = 0; i < a.size(); ++i) {
    switch (s) {
      case Scoring::l1:
        acc += std::abs(a[i] - b[i]);
        break;
      case Scoring::l2:
        acc += (a[i] - b[i]) * (a[i] - b[i]);
        break;
      case Scoring::chi_square:
        if (a[i] + b[i] > 0) acc += (a[i] - b[i]) * (a[i] - b[i]) / (a[i] + b[i]);
        break;
      case Scoring::kl:
        if (a[i] > 0) acc += a[i] * std::log(a[i] / (b[i] > 0 ? b[i] : eps));
        break;
      case Scoring::bhattacharyya:
        acc += std::sqrt(a[i] * b[i]);
        break;
      case Scoring::dot_product:
        acc += a[i] * b[i];
        break;
    }
  }
  switch (s) {
    case Scoring::l1:
      return 1 - acc / 2;
    case Scoring::l2:
      return 1 - std::sqrt(acc) / 2;
    case Scoring::chi_square:
      return 1 - acc / 2;
    default:
      return acc;
  }
}

TEST(BowScoring, SparseScoresEqualDenseDefinitions) {
  std::mt19937 rng(5);
  for (Scoring s :
       {Scoring::l1, Scoring::l2, Scoring::chi_square, Scoring::kl, Scoring::bhattacharyya, Scoring::dot_product}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> da, db;
      const BowVector a = random_bow(200, 0.2, s, rng, da), b = random_bow(200, 0.2, s, rng, db);
      EXPECT_NEAR(score(a, b, s), dense_score(da, db, s), 1e-9) << scoring_name(s);
    }
  }
}

TEST(BowScoring, L1IsOneForEqualAndZeroForDisjointVectors) {
  std::mt19937 rng(2);
  std::vector<double> d;
  const BowVector a = random_bow(100, 0.3, Scoring::l1, rng, d);
  EXPECT_NEAR(score(a, a, Scoring::l1), 1.0, 1e-12);
  BowVector shifted = a;
  for (auto& e : shifted.entries) e.first += 1000;
  EXPECT_NEAR(score(a, shifted, Scoring::l1), 0.0, 1e-12);
}

TEST(BowScoring, NamesRoundTripAndUnknownNamesFail) {
  for (Scoring s :
       {Scoring::l1, Scoring::l2, Scoring::chi_square, Scoring::kl, Scoring::bhattacharyya, Scoring::dot_product})
    EXPECT_EQ(scoring_from_name(scoring_name(s)), s);
  for (Weighting w : {Weighting::tf_idf, Weighting::tf, Weighting::idf, Weighting::binary})
    EXPECT_EQ(weighting_from_name(weighting_name(w)), w);
  EXPECT_THROW(scoring_from_name("l3"), Error);
  EXPECT_THROW(weighting_from_name("tfidf"), Error);
}

}  // namespace
}  // namespace nb::place
