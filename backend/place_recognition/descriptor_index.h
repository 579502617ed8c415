// Nearest neighbours of global image descriptors (learned place recognition): the cosine similarity of the
// descriptors standardised per dimension by the stored entries' mean and spread, by brute force.
#pragma once
#include <cstdint>
#include <vector>

#include "backend/place_recognition/database.h"

namespace nb::place {

class DescriptorIndex {
 public:
  explicit DescriptorIndex(int dimension);  // > 0
  // Stores `descriptor` scaled to unit length (nb::Error for the wrong size, a zero or non-finite vector); the
  // entry id is the number of entries before it.
  uint32_t add(const std::vector<float>& descriptor);
  // The `max_results` entries with id <= max_id (all when max_id < 0) most similar to `query`, best first: the
  // cosine of the two after each dimension is standardised by the mean and spread over all stored entries.
  std::vector<QueryResult> query(const std::vector<float>& query, int max_results, int64_t max_id = -1) const;

  int dimension() const { return dimension_; }
  size_t size() const { return data_.size() / static_cast<size_t>(dimension_); }

 private:
  std::vector<float> unit(const std::vector<float>& v) const;
  int dimension_;
  std::vector<float> data_;                // entries one after another
  std::vector<double> sum_, sum_squares_;  // per dimension over the entries
};

}  // namespace nb::place
