#include "backend/place_recognition/descriptor_index.h"

#include <algorithm>
#include <cmath>

#include "nb/base/error.h"

namespace nb::place {

DescriptorIndex::DescriptorIndex(int dimension) : dimension_(dimension) {
  if (dimension <= 0) fail("descriptor index: dimension must be positive, got ", dimension);
  sum_.assign(static_cast<size_t>(dimension), 0.0);
  sum_squares_.assign(static_cast<size_t>(dimension), 0.0);
}

std::vector<float> DescriptorIndex::unit(const std::vector<float>& v) const {
  if (v.size() != static_cast<size_t>(dimension_))
    fail("descriptor index: a descriptor of ", v.size(), " values, the index holds ", dimension_);
  double norm2 = 0;
  for (float x : v) norm2 += double(x) * x;
  if (!(norm2 > 0) || !std::isfinite(norm2)) fail("descriptor index: a zero or non-finite descriptor");
  const float s = static_cast<float>(1 / std::sqrt(norm2));
  std::vector<float> u(v.size());
  std::transform(v.begin(), v.end(), u.begin(), [s](float x) { return x * s; });
  return u;
}

uint32_t DescriptorIndex::add(const std::vector<float>& descriptor) {
  const std::vector<float> u = unit(descriptor);
  data_.insert(data_.end(), u.begin(), u.end());
  for (size_t k = 0; k < u.size(); ++k) sum_[k] += u[k], sum_squares_[k] += double(u[k]) * u[k];
  return static_cast<uint32_t>(size() - 1);
}

std::vector<QueryResult> DescriptorIndex::query(const std::vector<float>& query, int max_results,
                                                int64_t max_id) const {
  const std::vector<float> q = unit(query);
  const size_t D = static_cast<size_t>(dimension_), n = size();
  const size_t limit = max_id < 0 ? n : std::min(n, static_cast<size_t>(max_id) + 1);
  if (limit == 0) return {};
  // z = (x - mean) / spread per dimension over the stored entries: without it every pair of frames is > 0.98
  // similar (the pooled activations share one large component) and the revisit's margin drowns.
  std::vector<float> mean(D), inverse_spread(D), zq(D);
  double qq = 0;
  for (size_t k = 0; k < D; ++k) {
    const double m = sum_[k] / double(n), variance = sum_squares_[k] / double(n) - m * m;
    mean[k] = static_cast<float>(m);
    inverse_spread[k] = static_cast<float>(1 / std::sqrt(std::max(variance, 1e-12)));
    zq[k] = (q[k] - mean[k]) * inverse_spread[k];
    qq += double(zq[k]) * zq[k];
  }
  std::vector<QueryResult> results(limit);
  for (size_t i = 0; i < limit; ++i) {
    const float* e = data_.data() + i * D;
    float dot = 0, ee = 0;
    for (size_t k = 0; k < D; ++k) {
      const float z = (e[k] - mean[k]) * inverse_spread[k];
      dot += z * zq[k], ee += z * z;
    }
    results[i] = {static_cast<uint32_t>(i), ee > 0 && qq > 0 ? dot / std::sqrt(double(ee) * qq) : 0.0};
  }
  const size_t keep = std::min(results.size(), static_cast<size_t>(std::max(max_results, 0)));
  std::partial_sort(results.begin(), results.begin() + static_cast<long>(keep), results.end(),
                    [](const QueryResult& a, const QueryResult& b) { return a.score > b.score; });
  results.resize(keep);
  return results;
}

}  // namespace nb::place
