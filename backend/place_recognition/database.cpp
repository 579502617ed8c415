#include "backend/place_recognition/database.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"

namespace nb::place {
namespace {

constexpr char kMagic[8] = {'N', 'B', 'P', 'L', 'D', 'B', '0', '1'};

template <typename T>
void put(std::ostream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
template <typename T>
T get(std::istream& in, const std::string& path) {
  T v{};
  in.read(reinterpret_cast<char*>(&v), sizeof v);
  if (!in) fail(path, ": place database file is truncated");
  return v;
}

}  // namespace

Database::Database(const Vocabulary& vocabulary, int direct_index_levels)
    : vocabulary_(vocabulary), levels_(direct_index_levels), inverted_(vocabulary.num_words()) {}

uint32_t Database::add(const BowVector& bow, const FeatureVector& direct) {
  const auto id = static_cast<uint32_t>(bows_.size());
  for (const auto& [word, weight] : bow.entries) {
    if (word >= inverted_.size()) fail("place database: word ", word, " is not in the vocabulary");
    inverted_[word].push_back({id, weight});
  }
  bows_.push_back(bow);
  directs_.push_back(direct);
  return id;
}

uint32_t Database::add(const std::vector<Descriptor>& features) {
  BowVector bow;
  FeatureVector direct;
  vocabulary_.transform(features, bow, direct, std::max(0, levels_));
  if (levels_ < 0) direct = {};
  return add(bow, direct);
}

std::vector<QueryResult> Database::query(const BowVector& q, int max_results, int64_t max_id) const {
  const size_t n = bows_.size();
  const size_t limit = max_id < 0 ? n : std::min<size_t>(n, static_cast<size_t>(max_id) + 1);
  const Scoring scoring = vocabulary_.scoring();
  // Each scoring is an accumulation over the words shared by the query and an entry (see bow_vector.cpp).
  const double log_eps = std::log(std::numeric_limits<double>::epsilon());
  std::vector<double> acc(limit, 0.0);
  std::vector<char> seen(limit, 0);
  std::vector<uint32_t> touched;
  double kl_base = 0;  // KL(q || v) when v shares no word with q
  for (const auto& [word, qv] : q.entries) {
    if (word >= inverted_.size()) continue;
    if (scoring == Scoring::kl && qv > 0) kl_base += qv * (std::log(qv) - log_eps);
    for (const Posting& p : inverted_[word]) {
      if (p.id >= limit) break;
      const double v = p.weight;
      double term = 0;
      switch (scoring) {
        case Scoring::l1:
          term = std::abs(qv - v) - std::abs(qv) - std::abs(v);
          break;
        case Scoring::l2:
        case Scoring::dot_product:
          term = qv * v;
          break;
        case Scoring::chi_square:
          term = qv + v > 0 ? qv * v / (qv + v) : 0;
          break;
        case Scoring::kl:
          term = qv > 0 && v > 0 ? qv * (log_eps - std::log(v)) : 0;
          break;
        case Scoring::bhattacharyya:
          term = std::sqrt(qv * v);
          break;
      }
      if (!seen[p.id]) seen[p.id] = 1, touched.push_back(p.id);
      acc[p.id] += term;
    }
  }
  std::vector<QueryResult> results;
  results.reserve(touched.size());
  for (uint32_t id : touched) {
    const double a = acc[id];
    double s = 0;
    switch (scoring) {
      case Scoring::l1:
        s = -a / 2;
        break;
      case Scoring::l2:
        s = a >= 1 ? 1.0 : 1 - std::sqrt(2 - 2 * a) / 2;
        break;
      case Scoring::chi_square:
        s = 2 * a;
        break;
      case Scoring::kl:
        s = kl_base + a;
        break;
      case Scoring::bhattacharyya:
      case Scoring::dot_product:
        s = a;
        break;
    }
    results.push_back({id, s});
  }
  const bool lower_is_better = scoring == Scoring::kl;
  const auto better = [&](const QueryResult& x, const QueryResult& y) {
    if (x.score != y.score) return lower_is_better ? x.score < y.score : x.score > y.score;
    return x.id < y.id;
  };
  const size_t k = std::min(results.size(), static_cast<size_t>(std::max(0, max_results)));
  std::partial_sort(results.begin(), results.begin() + static_cast<std::ptrdiff_t>(k), results.end(), better);
  results.resize(k);
  return results;
}

void Database::save(const std::string& path) const {
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(kMagic, sizeof kMagic);
    put(out, vocabulary_.fingerprint());
    put(out, static_cast<int32_t>(levels_));
    put(out, static_cast<uint32_t>(bows_.size()));
    for (size_t i = 0; i < bows_.size(); ++i) {
      put(out, static_cast<uint32_t>(bows_[i].entries.size()));
      for (const auto& [w, v] : bows_[i].entries) put(out, w), put(out, v);
      put(out, static_cast<uint32_t>(directs_[i].nodes.size()));
      for (const auto& [node, features] : directs_[i].nodes) {
        put(out, node), put(out, static_cast<uint32_t>(features.size()));
        for (uint32_t f : features) put(out, f);
      }
    }
  });
}

void Database::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open place database");
  char magic[8] = {};
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof kMagic) != 0) fail(path, ": not an NB place database");
  if (get<uint64_t>(in, path) != vocabulary_.fingerprint())
    fail(path, ": place database was built with a different vocabulary");
  const int32_t levels = get<int32_t>(in, path);
  const uint32_t n = get<uint32_t>(in, path);
  Database loaded(vocabulary_, levels);
  for (uint32_t i = 0; i < n; ++i) {
    BowVector bow;
    FeatureVector direct;
    bow.entries.resize(get<uint32_t>(in, path));
    for (auto& e : bow.entries) e.first = get<WordId>(in, path), e.second = get<double>(in, path);
    direct.nodes.resize(get<uint32_t>(in, path));
    for (auto& [node, features] : direct.nodes) {
      node = get<NodeId>(in, path);
      features.resize(get<uint32_t>(in, path));
      for (uint32_t& f : features) f = get<uint32_t>(in, path);
    }
    loaded.add(bow, direct);
  }
  levels_ = loaded.levels_;
  bows_ = std::move(loaded.bows_);
  directs_ = std::move(loaded.directs_);
  inverted_ = std::move(loaded.inverted_);
}

}  // namespace nb::place
