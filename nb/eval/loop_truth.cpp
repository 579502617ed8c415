#include "nb/eval/loop_truth.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>

#include "nb/io/atomic_file.h"
#include "nb/io/line_reader.h"

namespace nb {
namespace {

// Whether cameras a and b meet the same-direction (or the opposite-direction) thresholds.
bool meets(const Pose& a, const Pose& b, const LoopCriteria& c, bool opposite) {
  const double max_d = opposite ? c.opposite_max_distance : c.max_distance;
  if ((a.translation() - b.translation()).squaredNorm() > max_d * max_d) return false;
  const double cos_angle = a.linear().col(2).dot(b.linear().col(2));
  return opposite ? cos_angle <= std::cos(c.opposite_min_angle_deg * M_PI / 180)
                  : cos_angle >= std::cos(c.max_angle_deg * M_PI / 180);
}

// A frame is no loop of itself, whatever min_gap says.
size_t frames_apart(const LoopCriteria& c) { return static_cast<size_t>(std::max(c.min_gap, 1)); }

}  // namespace

LoopCriteria LoopCriteria::same_place() {
  LoopCriteria c;
  c.min_gap = 0;
  c.max_distance = 10;
  c.max_angle_deg = 45;
  c.opposite_max_distance = 8;
  c.opposite_min_angle_deg = 135;
  return c;
}

LoopKind classify_loop(const std::vector<Pose>& T, size_t i, size_t j, const LoopCriteria& c) {
  if (i >= T.size() || j >= T.size() || (i > j ? i - j : j - i) < frames_apart(c)) return LoopKind::none;
  if (meets(T[i], T[j], c, false)) return LoopKind::same_direction;
  if (meets(T[i], T[j], c, true)) return LoopKind::opposite_direction;
  return LoopKind::none;
}

std::vector<LoopPair> find_loop_pairs(const std::vector<Pose>& T, const LoopCriteria& c, bool opposite) {
  // Each kind by its own thresholds (not classify_loop), so that criteria wide enough to overlap still
  // list a pair in both files.
  std::vector<LoopPair> pairs;
  const size_t gap = frames_apart(c);
  for (size_t j = 0; j < T.size(); ++j)
    for (size_t i = 0; i + gap <= j; ++i)
      if (meets(T[i], T[j], c, opposite)) pairs.push_back({i, j});
  return pairs;
}

void write_loop_pairs(const std::string& path, const std::vector<LoopPair>& pairs) {
  write_file_atomic(path, [&](std::ostream& os) {
    for (const LoopPair& p : pairs) os << p.i << ' ' << p.j << '\n';
  });
}

std::vector<LoopPair> read_loop_pairs(const std::string& path, bool optional) {
  if (optional && !std::filesystem::exists(path)) return {};
  LineReader reader(path);
  std::vector<LoopPair> pairs;
  for (std::string line; reader.next(line);) {
    const std::vector<double> v = reader.numbers(line);
    if (v.size() != 2) reader.error("expected 'i j', got " + std::to_string(v.size()) + " numbers");
    if (v[0] < 0 || v[1] <= v[0] || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
      reader.error("expected frame indices 0 <= i < j");
    pairs.push_back({static_cast<size_t>(v[0]), static_cast<size_t>(v[1])});
  }
  return pairs;
}

}  // namespace nb
