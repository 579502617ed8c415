// Vocabulary training and transform on descriptors drawn around known centres: the tree must separate the
// centres, weights must be the IDF of the generating process, and the transform must be the greedy descent.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

#include "backend/place_recognition/vocabulary.h"
#include "nb/base/error.h"

namespace nb::place {
namespace {

Descriptor random_descriptor(std::mt19937_64& rng) {
  Descriptor d;
  for (auto& b : d.bits) b = rng();
  return d;
}

Descriptor flip_bits(Descriptor d, int n, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> bit(0, 255);
  for (int i = 0; i < n; ++i) {
    const int b = bit(rng);
    d.bits[b >> 6] ^= uint64_t{1} << (b & 63);
  }
  return d;
}

struct ClusteredData {
  std::vector<Descriptor> centres;
  std::vector<std::vector<Descriptor>> images;
  std::vector<std::vector<int>> labels;  // centre of each descriptor
};

// 27 centres; image i shows centre c with probability depending on c (so IDF differs between words).
ClusteredData make_data(uint64_t seed) {
  std::mt19937_64 rng(seed);
  ClusteredData d;
  for (int c = 0; c < 27; ++c) d.centres.push_back(random_descriptor(rng));
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 40; ++i) {
    d.images.emplace_back();
    d.labels.emplace_back();
    for (int c = 0; c < 27; ++c) {
      if (u(rng) > 0.2 + 0.7 * c / 26.0) continue;
      for (int r = 0; r < 3; ++r) {
        d.images.back().push_back(flip_bits(d.centres[c], 12, rng));
        d.labels.back().push_back(c);
      }
    }
  }
  return d;
}

TEST(Vocabulary, TrainingKeepsClustersApartAndWeightsAreIdf) {
  const ClusteredData data = make_data(9);
  VocabularyParams p;
  p.k = 3, p.L = 4;
  const Vocabulary v = Vocabulary::train(data.images, p);
  EXPECT_LE(v.num_words(), 81u);
  EXPECT_GE(v.num_words(), 27u);

  // Words are pure (noise of 12 bits against ~128 between centres): purity, the share of descriptors whose
  // word's most frequent centre is their own, is near 1 (k-majority may still merge a pair in a local minimum).
  std::map<WordId, std::map<int, int>> centres_of;
  std::map<WordId, std::set<size_t>> images_of;
  for (size_t i = 0; i < data.images.size(); ++i)
    for (size_t f = 0; f < data.images[i].size(); ++f) {
      const WordId w = v.transform(data.images[i][f]);
      centres_of[w][data.labels[i][f]]++;
      images_of[w].insert(i);
    }
  int majority = 0, total = 0;
  for (const auto& [w, centres] : centres_of) {
    int most = 0;
    for (const auto& [c, n] : centres) most = std::max(most, n), total += n;
    majority += most;
  }
  EXPECT_GT(static_cast<double>(majority) / total, 0.95);
  // Each word's weight is its inverse document frequency log(N / images containing it).
  for (const auto& [w, images] : images_of) EXPECT_NEAR(v.word_weight(w), std::log(40.0 / images.size()), 1e-12);
}

TEST(Vocabulary, TransformIsGreedyDescentOverTheRecords) {
  const ClusteredData data = make_data(4);
  VocabularyParams p;
  p.k = 4, p.L = 3;
  const Vocabulary v = Vocabulary::train(data.images, p);
  const std::vector<Vocabulary::NodeRecord> rec = v.records();
  // Independent descent over the file-order records (children found by scanning parents).
  std::vector<std::vector<size_t>> children(rec.size() + 1);
  for (size_t i = 0; i < rec.size(); ++i) children[rec[i].parent].push_back(i + 1);
  std::vector<WordId> word_of_record(rec.size() + 1, Vocabulary::kNoWord);
  WordId next = 0;
  for (size_t i = 0; i < rec.size(); ++i)
    if (rec[i].is_leaf) word_of_record[i + 1] = next++;
  std::mt19937_64 rng(1);
  std::map<size_t, std::set<NodeId>> ancestors_of_parent;
  for (int t = 0; t < 300; ++t) {
    const Descriptor d = t % 2 ? random_descriptor(rng) : flip_bits(data.centres[t % 27], 20, rng);
    size_t node = 0, parent = 0;
    int depth = 0;
    while (!children[node].empty()) {
      ++depth;
      size_t best = children[node][0];
      for (size_t c : children[node])
        if (hamming(d, rec[c - 1].descriptor) < hamming(d, rec[best - 1].descriptor)) best = c;
      parent = node;
      node = best;
    }
    NodeId ancestor = 0;
    double w = 0;
    ASSERT_EQ(v.transform(d, &w, &ancestor, 1), word_of_record[node]);
    EXPECT_EQ(w, rec[node - 1].weight);
    if (depth == p.L) ancestors_of_parent[parent].insert(ancestor);
  }
  // One level up from the words at depth L is the word's parent: one
  // direct-index node per parent record, different parents giving different nodes.
  std::set<NodeId> distinct;
  for (const auto& [parent, ancestors] : ancestors_of_parent) {
    EXPECT_EQ(ancestors.size(), 1u);
    distinct.insert(*ancestors.begin());
  }
  EXPECT_EQ(distinct.size(), ancestors_of_parent.size());
}

TEST(Vocabulary, BowVectorsAreL1NormalisedTfIdf) {
  const ClusteredData data = make_data(2);
  VocabularyParams p;
  p.k = 3, p.L = 4;
  const Vocabulary v = Vocabulary::train(data.images, p);
  const std::vector<Descriptor>& image = data.images[5];
  BowVector bow;
  FeatureVector direct;
  v.transform(image, bow, direct, 2);
  std::map<WordId, double> expected;
  double total = 0;
  for (const Descriptor& d : image) {
    const WordId w = v.transform(d);
    expected[w] += v.word_weight(w);
    total += v.word_weight(w);
  }
  ASSERT_EQ(bow.size(), std::count_if(expected.begin(), expected.end(), [](const auto& e) { return e.second > 0; }));
  for (const auto& [w, x] : bow.entries) EXPECT_NEAR(x, expected[w] / total, 1e-12);
  EXPECT_NEAR(v.score(bow, bow), 1.0, 1e-12);
  // The direct index lists every feature once, under nodes sorted by id.
  size_t listed = 0;
  for (size_t i = 0; i < direct.nodes.size(); ++i) {
    listed += direct.nodes[i].second.size();
    if (i > 0) {
      EXPECT_LT(direct.nodes[i - 1].first, direct.nodes[i].first);
    }
  }
  EXPECT_EQ(listed, image.size());
}

TEST(Vocabulary, RejectsInconsistentRecords) {
  Vocabulary::NodeRecord leaf, inner;
  leaf.is_leaf = true;
  EXPECT_THROW(Vocabulary::from_records(2, 2, Scoring::l1, Weighting::tf_idf, {}), Error);
  inner.parent = 0;
  EXPECT_THROW(Vocabulary::from_records(2, 2, Scoring::l1, Weighting::tf_idf, {inner}), Error);  // inner, no children
  Vocabulary::NodeRecord forward = leaf;
  forward.parent = 2;
  EXPECT_THROW(Vocabulary::from_records(2, 2, Scoring::l1, Weighting::tf_idf, {forward, leaf}), Error);
  EXPECT_NO_THROW(Vocabulary::from_records(2, 2, Scoring::l1, Weighting::tf_idf, {leaf, leaf}));
}

}  // namespace
}  // namespace nb::place
