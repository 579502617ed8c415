// Hierarchical vocabulary of binary words (DBoW2-style, Galvez-Lopez & Tardos 2012): k-majority tree with
// k-means++ seeding, TF-IDF weights, transform of descriptors into a bag-of-words vector and direct index.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "backend/place_recognition/binary_descriptor.h"
#include "backend/place_recognition/bow_vector.h"
#include "backend/place_recognition/feature_vector.h"

namespace nb::place {

struct VocabularyParams {
  int k = 10;  // branching factor
  int L = 6;   // depth: at most k^L words
  Weighting weighting = Weighting::tf_idf;
  Scoring scoring = Scoring::l1;
  int max_iterations = 15;  // k-majority iterations per node (stops earlier when assignments settle)
  uint64_t seed = 1;
  int threads = 1;  // for the assignment step of large nodes
};

class Vocabulary {
 public:
  static constexpr WordId kNoWord = 0xffffffffu;

  // One node as vocabulary files describe it: parent (0 = root, nodes numbered from 1 in file order),
  // descriptor and word weight (meaningful for leaves only).
  struct NodeRecord {
    NodeId parent = 0;
    bool is_leaf = false;
    Descriptor descriptor;
    double weight = 0;
  };

  Vocabulary() = default;
  // From records in file order (each parent listed before its children). Leaves become words numbered in
  // file order, as DBoW2 numbers them. nb::Error if the structure is inconsistent.
  static Vocabulary from_records(int k, int L, Scoring scoring, Weighting weighting,
                                 const std::vector<NodeRecord>& records);
  // Trains on the descriptors of a set of images (one vector per image; the images count for IDF).
  // `progress(fraction)` is called as clustering advances.
  static Vocabulary train(const std::vector<std::vector<Descriptor>>& images, const VocabularyParams& params,
                          const std::function<void(double)>& progress = {});

  int k() const { return k_; }
  int L() const { return L_; }
  Scoring scoring() const { return scoring_; }
  Weighting weighting() const { return weighting_; }
  bool empty() const { return words_.empty(); }
  size_t num_words() const { return words_.size(); }
  size_t num_nodes() const { return descriptor_.size(); }  // including the root
  // Hash of the structure and words, so a database can check it was built with this vocabulary.
  uint64_t fingerprint() const { return fingerprint_; }

  // The word of a descriptor (greedy descent: the closest child at each level), its weight, and the
  // ancestor of the word `levels_up` levels above the words (the word itself when 0; the root when
  // levels_up >= L; a leaf shallower than that level is its own ancestor).
  WordId transform(const Descriptor& d, double* weight = nullptr, NodeId* node = nullptr, int levels_up = 0) const;
  // Bag-of-words vector of an image, normalised for the vocabulary's scoring.
  BowVector transform(const std::vector<Descriptor>& features) const;
  // The same plus the direct index at `levels_up` levels above the words.
  void transform(const std::vector<Descriptor>& features, BowVector& bow, FeatureVector& direct, int levels_up) const;
  double score(const BowVector& a, const BowVector& b) const { return nb::place::score(a, b, scoring_); }

  double word_weight(WordId w) const { return weight_[words_[w]]; }
  const Descriptor& word_descriptor(WordId w) const { return descriptor_[words_[w]]; }

  // Nodes in file order (for writers): records whose parent ids refer to that order.
  std::vector<NodeRecord> records() const;

  // Internal layout (children of a node are contiguous, breadth first), exposed for the binary format.
  struct Layout {
    std::vector<Descriptor> descriptor;
    std::vector<double> weight;
    std::vector<uint32_t> parent, first_child, n_children, word;
    std::vector<NodeId> file_order;  // internal ids of nodes 1..n-1 in file order
  };
  Layout layout() const;
  static Vocabulary from_layout(int k, int L, Scoring scoring, Weighting weighting, Layout layout);

 private:
  void finalise();  // derives words_ and fingerprint_ and checks the layout

  int k_ = 0, L_ = 0;
  Scoring scoring_ = Scoring::l1;
  Weighting weighting_ = Weighting::tf_idf;
  std::vector<Descriptor> descriptor_;
  std::vector<double> weight_;
  std::vector<uint32_t> parent_, first_child_, n_children_, word_;
  std::vector<NodeId> file_order_;
  std::vector<NodeId> words_;  // word id -> node
  // What the descent reads, packed so that a child's descriptor and its own children share cache lines.
  struct TreeNode {
    Descriptor descriptor;
    uint32_t first;  // first child, or the word id of a leaf
    uint32_t count;  // children (0 = leaf)
  };
  std::vector<TreeNode> tree_;
  uint64_t fingerprint_ = 0;
};

}  // namespace nb::place
