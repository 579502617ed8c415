// Bag-of-words vectors: sparse (word id, weight) lists sorted by word, with the weighting and scoring
// schemes of DBoW2 (Galvez-Lopez & Tardos 2012) and their integer codes in the DBoW2 text format.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace nb::place {

// Codes as in the DBoW2 / ORB-SLAM2 vocabulary header "k L scoring weighting".
enum class Weighting { tf_idf = 0, tf = 1, idf = 2, binary = 3 };
enum class Scoring { l1 = 0, l2 = 1, chi_square = 2, kl = 3, bhattacharyya = 4, dot_product = 5 };

Weighting weighting_from_name(const std::string& name);  // "tf_idf", "tf", "idf", "binary"
Scoring scoring_from_name(const std::string& name);      // "l1", "l2", "chi_square", "kl", "bhattacharyya", "dot"
std::string weighting_name(Weighting w);
std::string scoring_name(Scoring s);

using WordId = uint32_t;

struct BowVector {
  std::vector<std::pair<WordId, double>> entries;  // sorted by word id, unique

  bool empty() const { return entries.empty(); }
  size_t size() const { return entries.size(); }
};

// The norm a scoring expects its vectors to be normalised with (L1, L2, or none for the dot product).
enum class Norm { none, l1, l2 };
Norm norm_for(Scoring s);
void normalise(BowVector& v, Norm norm);

// Similarity of two vectors normalised with norm_for(scoring): L1 1 - |a - b|_1 / 2 and L2 1 - |a - b|_2 / 2
// (both in [0, 1]), chi-square 1 - chi^2 / 2, Bhattacharyya sum sqrt(a b), dot product a.b. KL is the
// divergence KL(a || b) (0 when equal, larger when less alike), as DBoW2 reports it.
double score(const BowVector& a, const BowVector& b, Scoring scoring);

}  // namespace nb::place
