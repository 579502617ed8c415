#include "backend/place_recognition/bow_vector.h"

#include <cmath>
#include <limits>

#include "nb/base/error.h"

namespace nb::place {

Weighting weighting_from_name(const std::string& name) {
  if (name == "tf_idf") return Weighting::tf_idf;
  if (name == "tf") return Weighting::tf;
  if (name == "idf") return Weighting::idf;
  if (name == "binary") return Weighting::binary;
  fail("unknown weighting '", name, "' (tf_idf, tf, idf, binary)");
}

Scoring scoring_from_name(const std::string& name) {
  if (name == "l1") return Scoring::l1;
  if (name == "l2") return Scoring::l2;
  if (name == "chi_square") return Scoring::chi_square;
  if (name == "kl") return Scoring::kl;
  if (name == "bhattacharyya") return Scoring::bhattacharyya;
  if (name == "dot") return Scoring::dot_product;
  fail("unknown scoring '", name, "' (l1, l2, chi_square, kl, bhattacharyya, dot)");
}

std::string weighting_name(Weighting w) {
  switch (w) {
    case Weighting::tf_idf:
      return "tf_idf";
    case Weighting::tf:
      return "tf";
    case Weighting::idf:
      return "idf";
    case Weighting::binary:
      return "binary";
  }
  return "?";
}

std::string scoring_name(Scoring s) {
  switch (s) {
    case Scoring::l1:
      return "l1";
    case Scoring::l2:
      return "l2";
    case Scoring::chi_square:
      return "chi_square";
    case Scoring::kl:
      return "kl";
    case Scoring::bhattacharyya:
      return "bhattacharyya";
    case Scoring::dot_product:
      return "dot";
  }
  return "?";
}

Norm norm_for(Scoring s) {
  switch (s) {
    case Scoring::l2:
      return Norm::l2;
    case Scoring::dot_product:
      return Norm::none;
    default:
      return Norm::l1;  // L1, chi-square, KL and Bhattacharyya compare distributions
  }
}

void normalise(BowVector& v, Norm norm) {
  if (norm == Norm::none || v.empty()) return;
  double n = 0;
  for (const auto& e : v.entries) n += norm == Norm::l1 ? std::abs(e.second) : e.second * e.second;
  if (norm == Norm::l2) n = std::sqrt(n);
  if (n <= 0) return;
  for (auto& e : v.entries) e.second /= n;
}

namespace {

// Calls f(a_value, b_value) for every word in both vectors, and g(value) for words in only one of them
// (with `in_a` telling which).
template <typename Both, typename Only>
void merge(const BowVector& a, const BowVector& b, Both f, Only g) {
  auto ia = a.entries.begin(), ib = b.entries.begin();
  while (ia != a.entries.end() || ib != b.entries.end()) {
    if (ib == b.entries.end() || (ia != a.entries.end() && ia->first < ib->first)) {
      g(ia->second, true);
      ++ia;
    } else if (ia == a.entries.end() || ib->first < ia->first) {
      g(ib->second, false);
      ++ib;
    } else {
      f(ia->second, ib->second);
      ++ia, ++ib;
    }
  }
}

}  // namespace

double score(const BowVector& a, const BowVector& b, Scoring scoring) {
  double s = 0;
  const auto ignore = [](double, bool) {};
  switch (scoring) {
    case Scoring::l1:
      // |a - b|_1 = 2 + sum over shared words of (|a_i - b_i| - |a_i| - |b_i|) for L1-unit vectors.
      merge(
          a, b, [&](double x, double y) { s += std::abs(x - y) - std::abs(x) - std::abs(y); }, ignore);
      return -s / 2;
    case Scoring::l2:
      // |a - b|_2 = sqrt(2 - 2 a.b) for unit vectors; similarity 1 - |a - b|_2 / 2.
      merge(
          a, b, [&](double x, double y) { s += x * y; }, ignore);
      return s >= 1 ? 1.0 : 1 - std::sqrt(2 - 2 * s) / 2;
    case Scoring::chi_square:
      // 1 - chi^2/2 with chi^2 = sum (a-b)^2/(a+b) = 2 - 4 sum over shared a b/(a+b) (positive entries).
      merge(
          a, b,
          [&](double x, double y) {
            if (x + y > 0) s += x * y / (x + y);
          },
          ignore);
      return 2 * s;
    case Scoring::kl: {
      // KL(a||b) = sum a log(a/b); words absent from b get b = epsilon.
      const double log_eps = std::log(std::numeric_limits<double>::epsilon());
      merge(
          a, b,
          [&](double x, double y) {
            if (x > 0 && y > 0) s += x * std::log(x / y);
          },
          [&](double x, bool in_a) {
            if (in_a && x > 0) s += x * (std::log(x) - log_eps);
          });
      return s;  // a divergence: 0 for identical vectors, larger is less similar
    }
    case Scoring::bhattacharyya:
      merge(
          a, b, [&](double x, double y) { s += std::sqrt(x * y); }, ignore);
      return s;
    case Scoring::dot_product:
      merge(
          a, b, [&](double x, double y) { s += x * y; }, ignore);
      return s;
  }
  return s;
}

}  // namespace nb::place
