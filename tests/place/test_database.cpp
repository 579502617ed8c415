// Inverted-index database queries against brute-force scoring of every entry, exclusion of recent entries,
// and save/load.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "backend/place_recognition/database.h"
#include "nb/base/error.h"
#include "support/test_data.h"

namespace nb::place {
namespace {

std::vector<std::vector<Descriptor>> random_images(int n, int per_image, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<Descriptor>> images(static_cast<size_t>(n));
  for (auto& im : images)
    for (int f = 0; f < per_image; ++f) {
      Descriptor d;
      for (auto& b : d.bits) b = rng();
      im.push_back(d);
    }
  return images;
}

Vocabulary train(Scoring scoring) {
  VocabularyParams p;
  p.k = 5, p.L = 3, p.scoring = scoring, p.max_iterations = 5;
  return Vocabulary::train(random_images(20, 50, 1), p);
}

TEST(Database, QueriesEqualBruteForceForEveryScoring) {
  const auto images = random_images(60, 40, 2);
  for (Scoring s :
       {Scoring::l1, Scoring::l2, Scoring::chi_square, Scoring::kl, Scoring::bhattacharyya, Scoring::dot_product}) {
    const Vocabulary v = train(s);
    Database db(v);
    for (const auto& im : images) db.add(im);
    for (int q = 0; q < 5; ++q) {
      const BowVector query = v.transform(random_images(1, 40, 100 + q)[0]);
      const std::vector<QueryResult> got = db.query(query, 10, 39);
      // Brute force over entries 0..39 sharing a word with the query.
      std::vector<QueryResult> expected;
      for (uint32_t id = 0; id < 40; ++id) {
        bool shares = false;
        for (const auto& e : query.entries)
          for (const auto& f : db.bow(id).entries) shares |= e.first == f.first;
        if (shares) expected.push_back({id, v.score(query, db.bow(id))});
      }
      const bool lower = s == Scoring::kl;
      std::sort(expected.begin(), expected.end(), [&](const QueryResult& a, const QueryResult& b) {
        return lower ? a.score < b.score : a.score > b.score;
      });
      ASSERT_EQ(got.size(), std::min<size_t>(10, expected.size())) << scoring_name(s);
      for (size_t i = 0; i < got.size(); ++i) {
        EXPECT_NEAR(got[i].score, expected[i].score, 1e-9) << scoring_name(s) << " rank " << i;
        EXPECT_LE(got[i].id, 39u);
      }
    }
  }
}

TEST(Database, FindsTheSameImageFirst) {
  const Vocabulary v = train(Scoring::l1);
  const auto images = random_images(30, 60, 3);
  Database db(v);
  for (const auto& im : images) db.add(im);
  for (uint32_t i = 0; i < 30; ++i) {
    const auto r = db.query(v.transform(images[i]), 1);
    ASSERT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].id, i);
    EXPECT_NEAR(r[0].score, 1.0, 1e-9);
  }
}

TEST(Database, SaveLoadKeepsQueriesAndChecksTheVocabulary) {
  const Vocabulary v = train(Scoring::l1);
  const auto images = random_images(25, 40, 4);
  Database db(v, 2);
  for (const auto& im : images) db.add(im);
  const std::string path = test::temp_dir("place_db") + "/db.bin";
  db.save(path);
  Database loaded(v);
  loaded.load(path);
  ASSERT_EQ(loaded.size(), db.size());
  EXPECT_EQ(loaded.direct_index_levels(), 2);
  const BowVector q = v.transform(images[7]);
  const auto a = db.query(q, 5), b = loaded.query(q, 5);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].score, b[i].score);
  }
  EXPECT_EQ(loaded.direct_index(3).nodes, db.direct_index(3).nodes);

  VocabularyParams p;
  p.k = 5, p.L = 3, p.seed = 99;
  const Vocabulary other = Vocabulary::train(random_images(20, 50, 1), p);
  Database wrong(other);
  EXPECT_THROW(wrong.load(path), Error);
}

}  // namespace
}  // namespace nb::place
