// Image database for place recognition: an inverted index (word -> images, weights) for top-k queries,
// the direct indices of the images for guided matching, and save/load tied to the vocabulary's fingerprint.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "backend/place_recognition/vocabulary.h"

namespace nb::place {

struct QueryResult {
  uint32_t id = 0;  // entry id: the order of add() calls, from 0
  double score = 0;
};

class Database {
 public:
  // `direct_index_levels`: levels above the words at which add(features) stores direct indices (< 0: none).
  // The vocabulary must outlive the database.
  explicit Database(const Vocabulary& vocabulary, int direct_index_levels = 4);

  uint32_t add(const BowVector& bow, const FeatureVector& direct = {});
  // Transforms the image's descriptors and adds them.
  uint32_t add(const std::vector<Descriptor>& features);

  // The best `max_results` entries with id <= max_id (all when max_id < 0) that share at least one word with
  // `query`, best first (highest similarity; lowest divergence for KL).
  std::vector<QueryResult> query(const BowVector& query, int max_results, int64_t max_id = -1) const;

  size_t size() const { return bows_.size(); }
  int direct_index_levels() const { return levels_; }
  const BowVector& bow(uint32_t id) const { return bows_.at(id); }
  const FeatureVector& direct_index(uint32_t id) const { return directs_.at(id); }
  const Vocabulary& vocabulary() const { return vocabulary_; }

  void save(const std::string& path) const;  // atomic
  // Replaces the contents with a saved database; nb::Error if it was built with another vocabulary.
  void load(const std::string& path);

 private:
  struct Posting {
    uint32_t id;
    double weight;
  };
  const Vocabulary& vocabulary_;
  int levels_;
  std::vector<BowVector> bows_;
  std::vector<FeatureVector> directs_;
  std::vector<std::vector<Posting>> inverted_;  // word -> entries, in increasing id
};

}  // namespace nb::place
