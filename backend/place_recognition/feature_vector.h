// Direct index of one image: vocabulary node (at a chosen level above the words) -> indices of the image's
// features that fall under it. Matching is then restricted to features sharing a node.
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

namespace nb::place {

using NodeId = uint32_t;

struct FeatureVector {
  std::vector<std::pair<NodeId, std::vector<uint32_t>>> nodes;  // sorted by node id

  bool empty() const { return nodes.empty(); }
};

// Calls f(features_a, features_b) for every node present in both vectors.
template <typename F>
void for_each_shared_node(const FeatureVector& a, const FeatureVector& b, F f) {
  auto ia = a.nodes.begin(), ib = b.nodes.begin();
  while (ia != a.nodes.end() && ib != b.nodes.end()) {
    if (ia->first < ib->first) {
      ++ia;
    } else if (ib->first < ia->first) {
      ++ib;
    } else {
      f(ia->second, ib->second);
      ++ia, ++ib;
    }
  }
}

}  // namespace nb::place
