#include "backend/place_recognition/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>
#include <random>

#include "nb/base/error.h"
#include "nb/base/parallel_for.h"

namespace nb::place {

Vocabulary Vocabulary::from_records(int k, int L, Scoring scoring, Weighting weighting,
                                    const std::vector<NodeRecord>& records) {
  const size_t n = records.size() + 1;  // plus the root
  std::vector<std::vector<NodeId>> children(n);
  for (size_t f = 1; f < n; ++f) {
    const NodeRecord& r = records[f - 1];
    if (r.parent >= f) fail("vocabulary node ", f, ": parent ", r.parent, " is not listed before it");
    if (records.size() >= r.parent && r.parent > 0 && records[r.parent - 1].is_leaf)
      fail("vocabulary node ", f, ": parent ", r.parent, " is a leaf");
    children[r.parent].push_back(static_cast<NodeId>(f));
  }
  for (size_t f = 1; f < n; ++f)
    if (!records[f - 1].is_leaf && children[f].empty())
      fail("vocabulary node ", f, " is not a leaf but has no children");
  if (children[0].empty()) fail("vocabulary has no nodes");

  // Breadth-first renumbering so that the children of each node are contiguous.
  Vocabulary v;
  v.k_ = k, v.L_ = L, v.scoring_ = scoring, v.weighting_ = weighting;
  v.descriptor_.resize(n), v.weight_.assign(n, 0.0), v.parent_.assign(n, 0), v.first_child_.assign(n, 0);
  v.n_children_.assign(n, 0), v.word_.assign(n, kNoWord);
  std::vector<NodeId> new_id(n, 0);
  std::deque<NodeId> queue{0};  // file ids
  NodeId next = 1;
  while (!queue.empty()) {
    const NodeId f = queue.front();
    queue.pop_front();
    const NodeId u = new_id[f];
    v.first_child_[u] = next;
    v.n_children_[u] = static_cast<uint32_t>(children[f].size());
    for (NodeId c : children[f]) {
      new_id[c] = next;
      const NodeRecord& r = records[c - 1];
      v.descriptor_[next] = r.descriptor;
      v.weight_[next] = r.weight;
      v.parent_[next] = u;
      ++next;
      queue.push_back(c);
    }
  }
  v.file_order_.resize(n - 1);
  WordId words = 0;
  for (size_t f = 1; f < n; ++f) {
    v.file_order_[f - 1] = new_id[f];
    if (records[f - 1].is_leaf) v.word_[new_id[f]] = words++;
  }
  v.finalise();
  return v;
}

void Vocabulary::finalise() {
  const size_t n = descriptor_.size();
  if (n < 2 || weight_.size() != n || parent_.size() != n || first_child_.size() != n || n_children_.size() != n ||
      word_.size() != n || file_order_.size() != n - 1)
    fail("vocabulary: inconsistent node arrays");
  size_t n_words = 0;
  for (size_t u = 0; u < n; ++u) {
    if (n_children_[u] > 0 && (first_child_[u] <= u || first_child_[u] + n_children_[u] > n))
      fail("vocabulary: node ", u, " has children outside the node table");
    if ((n_children_[u] == 0) != (word_[u] != kNoWord)) fail("vocabulary: node ", u, " is a leaf without a word");
    if (word_[u] != kNoWord) ++n_words;
  }
  words_.assign(n_words, kNoWord);
  for (size_t u = 0; u < n; ++u)
    if (word_[u] != kNoWord) {
      if (word_[u] >= n_words || words_[word_[u]] != kNoWord) fail("vocabulary: word ids are not 0..", n_words - 1);
      words_[word_[u]] = static_cast<NodeId>(u);
    }
  tree_.resize(n);
  for (size_t u = 0; u < n; ++u)
    tree_[u] = {descriptor_[u], n_children_[u] ? first_child_[u] : word_[u], n_children_[u]};
  // FNV-1a over the shape, word ids and descriptors.
  uint64_t h = 1469598103934665603ull;
  const auto mix = [&h](uint64_t x) { h = (h ^ x) * 1099511628211ull; };
  mix(static_cast<uint64_t>(k_)), mix(static_cast<uint64_t>(L_)), mix(n);
  for (size_t u = 0; u < n; ++u) {
    mix(parent_[u]), mix(word_[u]);
    for (uint64_t b : descriptor_[u].bits) mix(b);
  }
  fingerprint_ = h;
}

WordId Vocabulary::transform(const Descriptor& d, double* weight, NodeId* node, int levels_up) const {
  const int target_level = L_ - levels_up;
  NodeId u = 0, ancestor = 0;
  int level = 0;
  while (tree_[u].count > 0) {
    const NodeId first = tree_[u].first, end = first + tree_[u].count;
    NodeId best = first;
    int best_d = hamming(d, tree_[first].descriptor);
    for (NodeId c = first + 1; c < end; ++c) {
      const int dist = hamming(d, tree_[c].descriptor);
      if (dist < best_d) best_d = dist, best = c;
    }
    u = best;
    if (++level <= target_level) ancestor = u;
  }
  if (weight) *weight = weight_[u];
  if (node) *node = ancestor;
  return tree_[u].first;
}

void Vocabulary::transform(const std::vector<Descriptor>& features, BowVector& bow, FeatureVector& direct,
                           int levels_up) const {
  std::vector<std::pair<WordId, double>> words;
  std::vector<std::pair<NodeId, uint32_t>> nodes;
  words.reserve(features.size());
  nodes.reserve(features.size());
  for (size_t i = 0; i < features.size(); ++i) {
    double w = 0;
    NodeId node = 0;
    const WordId id = transform(features[i], &w, &node, levels_up);
    nodes.emplace_back(node, static_cast<uint32_t>(i));
    if (w > 0) words.emplace_back(id, w);  // words present in every training image carry no information
  }
  std::sort(words.begin(), words.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  bow.entries.clear();
  const bool accumulate = weighting_ == Weighting::tf_idf || weighting_ == Weighting::tf;
  for (const auto& w : words) {
    if (!bow.entries.empty() && bow.entries.back().first == w.first) {
      if (accumulate) bow.entries.back().second += w.second;
    } else {
      bow.entries.push_back(w);
    }
  }
  const Norm norm = norm_for(scoring_);
  if (accumulate && norm == Norm::none && !features.empty())
    for (auto& e : bow.entries) e.second /= static_cast<double>(features.size());  // term frequency n_id / n_d
  normalise(bow, norm);

  std::sort(nodes.begin(), nodes.end());
  direct.nodes.clear();
  for (const auto& [node, index] : nodes) {
    if (direct.nodes.empty() || direct.nodes.back().first != node) direct.nodes.push_back({node, {}});
    direct.nodes.back().second.push_back(index);
  }
}

BowVector Vocabulary::transform(const std::vector<Descriptor>& features) const {
  BowVector bow;
  FeatureVector direct;
  transform(features, bow, direct, 0);
  return bow;
}

std::vector<Vocabulary::NodeRecord> Vocabulary::records() const {
  std::vector<NodeId> file_id(descriptor_.size(), 0);
  for (size_t f = 0; f < file_order_.size(); ++f) file_id[file_order_[f]] = static_cast<NodeId>(f + 1);
  std::vector<NodeRecord> out(file_order_.size());
  for (size_t f = 0; f < file_order_.size(); ++f) {
    const NodeId u = file_order_[f];
    out[f] = {file_id[parent_[u]], n_children_[u] == 0, descriptor_[u], weight_[u]};
  }
  return out;
}

Vocabulary::Layout Vocabulary::layout() const {
  return {descriptor_, weight_, parent_, first_child_, n_children_, word_, file_order_};
}

Vocabulary Vocabulary::from_layout(int k, int L, Scoring scoring, Weighting weighting, Layout layout) {
  Vocabulary v;
  v.k_ = k, v.L_ = L, v.scoring_ = scoring, v.weighting_ = weighting;
  v.descriptor_ = std::move(layout.descriptor);
  v.weight_ = std::move(layout.weight);
  v.parent_ = std::move(layout.parent);
  v.first_child_ = std::move(layout.first_child);
  v.n_children_ = std::move(layout.n_children);
  v.word_ = std::move(layout.word);
  v.file_order_ = std::move(layout.file_order);
  v.finalise();
  return v;
}

// ---- training --------------------------------------------------------------------------------------------

namespace {

// Descriptors per parallel item of the assignment step: enough that handing items out costs nothing
// beside the distances, and a small node is one item, assigned on the calling thread.
constexpr size_t kAssignChunk = 10000;

struct Cluster {
  Descriptor centre;
  std::vector<uint32_t> members;
};

// k-majority clustering of descriptors[indices] with k-means++ seeding (Arthur & Vassilvitskii 2007, on
// Hamming distance). Fewer than k distinct descriptors: one cluster per distinct descriptor.
std::vector<Cluster> cluster_k_majority(const std::vector<Descriptor>& all, const std::vector<uint32_t>& indices,
                                        const VocabularyParams& params, std::mt19937_64& rng) {
  const size_t n = indices.size();
  std::vector<Descriptor> centres;
  std::vector<double> d2(n);
  {
    centres.push_back(all[indices[std::uniform_int_distribution<size_t>(0, n - 1)(rng)]]);
    for (size_t i = 0; i < n; ++i) d2[i] = std::pow(hamming(all[indices[i]], centres[0]), 2);
    while (static_cast<int>(centres.size()) < params.k) {
      const double total = std::accumulate(d2.begin(), d2.end(), 0.0);
      if (total <= 0) break;  // every descriptor equals a centre already
      double r = std::uniform_real_distribution<double>(0, total)(rng);
      size_t pick = 0;
      while (pick + 1 < n && (r -= d2[pick]) >= 0) ++pick;
      if (d2[pick] <= 0) continue;  // rounding landed on a zero-weight descriptor; draw again
      centres.push_back(all[indices[pick]]);
      for (size_t i = 0; i < n; ++i) d2[i] = std::min(d2[i], std::pow(hamming(all[indices[i]], centres.back()), 2));
    }
  }
  std::vector<uint32_t> assign(n, 0), previous;
  for (int it = 0; it < params.max_iterations; ++it) {
    parallel_for((n + kAssignChunk - 1) / kAssignChunk,
                 [&](size_t chunk) {
                   for (size_t i = chunk * kAssignChunk; i < std::min(n, (chunk + 1) * kAssignChunk); ++i) {
                     int best_d = 257;
                     for (size_t c = 0; c < centres.size(); ++c) {
                       const int d = hamming(all[indices[i]], centres[c]);
                       if (d < best_d) best_d = d, assign[i] = static_cast<uint32_t>(c);
                     }
                   }
                 },
                 params.threads);
    if (assign == previous || it + 1 == params.max_iterations) break;
    previous = assign;
    std::vector<std::vector<uint32_t>> members(centres.size());
    for (size_t i = 0; i < n; ++i) members[assign[i]].push_back(indices[i]);
    std::vector<Descriptor> updated;
    for (const auto& m : members)
      if (!m.empty()) updated.push_back(majority(all, m));  // an emptied cluster is dropped
    centres = std::move(updated);
  }
  std::vector<Cluster> out(centres.size());
  for (size_t c = 0; c < centres.size(); ++c) out[c].centre = centres[c];
  for (size_t i = 0; i < n; ++i) out[assign[i]].members.push_back(indices[i]);
  out.erase(std::remove_if(out.begin(), out.end(), [](const Cluster& c) { return c.members.empty(); }), out.end());
  return out;
}

}  // namespace

Vocabulary Vocabulary::train(const std::vector<std::vector<Descriptor>>& images, const VocabularyParams& params,
                             const std::function<void(double)>& progress) {
  if (params.k < 2 || params.L < 1)
    fail("vocabulary training needs k >= 2 and L >= 1, got k=", params.k, " L=", params.L);
  std::vector<Descriptor> all;
  for (const auto& im : images) all.insert(all.end(), im.begin(), im.end());
  if (all.empty()) fail("vocabulary training: no descriptors");

  struct Work {
    NodeId file_id;
    int level;
    std::vector<uint32_t> indices;
  };
  std::vector<NodeRecord> records;
  std::deque<Work> queue;
  queue.push_back({0, 0, std::vector<uint32_t>(all.size())});
  std::iota(queue.front().indices.begin(), queue.front().indices.end(), 0u);
  std::mt19937_64 rng(params.seed);
  size_t settled = 0;  // descriptors that reached a leaf, for the progress report
  while (!queue.empty()) {
    Work w = std::move(queue.front());
    queue.pop_front();
    std::vector<Cluster> clusters = cluster_k_majority(all, w.indices, params, rng);
    for (Cluster& c : clusters) {
      const bool same =
          std::all_of(c.members.begin(), c.members.end(), [&](uint32_t i) { return all[i] == all[c.members[0]]; });
      const bool leaf = w.level + 1 >= params.L || same;
      records.push_back({w.file_id, leaf, c.centre, 0.0});
      if (leaf) {
        settled += c.members.size();
      } else {
        queue.push_back({static_cast<NodeId>(records.size()), w.level + 1, std::move(c.members)});
      }
    }
    if (progress) progress(static_cast<double>(settled) / static_cast<double>(all.size()));
  }
  Vocabulary v = from_records(params.k, params.L, params.scoring, params.weighting, records);

  // Word weights: IDF = log(N / n_i) over the training images, counting each image once per word.
  const bool idf = params.weighting == Weighting::tf_idf || params.weighting == Weighting::idf;
  std::vector<uint32_t> images_with(v.num_words(), 0), last_image(v.num_words(), 0xffffffffu);
  if (idf)
    for (uint32_t im = 0; im < images.size(); ++im)
      for (const Descriptor& d : images[im]) {
        const WordId w = v.transform(d);
        if (last_image[w] != im) last_image[w] = im, ++images_with[w];
      }
  const double n_images = static_cast<double>(images.size());
  for (WordId w = 0; w < v.num_words(); ++w)
    // A word no training image reaches is treated as the rarest possible (seen in one image).
    v.weight_[v.words_[w]] = idf ? std::log(n_images / std::max<uint32_t>(1, images_with[w])) : 1.0;
  return v;
}

}  // namespace nb::place
