#include "backend/place_recognition/loop_evaluation.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "nb/io/line_reader.h"

namespace nb::place {

std::vector<std::pair<int, int>> read_loop_pair_file(const std::string& path, bool optional) {
  if (optional && !std::filesystem::exists(path)) return {};
  LineReader in(path);
  std::vector<std::pair<int, int>> out;
  for (std::string line; in.next(line);) {
    const std::vector<double> v = in.numbers(line);
    if (v.size() < 2 || v[0] < 0 || v[1] < 0 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
      in.error("expected two frame indices 'i j'");
    out.emplace_back(static_cast<int>(v[0]), static_cast<int>(v[1]));
  }
  return out;
}

LoopKind classify_loop(const std::vector<Pose>& T, int i, int j, const LoopTruthCriteria& c) {
  if (i < 0 || j < 0 || static_cast<size_t>(std::max(i, j)) >= T.size()) return LoopKind::none;
  const double distance = (T[i].translation() - T[j].translation()).norm();
  const double cos_angle = T[i].linear().col(2).dot(T[j].linear().col(2));
  const double angle = std::acos(std::clamp(cos_angle, -1.0, 1.0)) * 180 / M_PI;
  if (distance <= c.max_distance && angle <= c.max_angle_deg) return LoopKind::same_direction;
  if (distance <= c.opposite_max_distance && angle >= c.opposite_min_angle_deg) return LoopKind::opposite_direction;
  return LoopKind::none;
}

LoopScores evaluate_loops(const std::vector<Loop>& loops, const std::vector<Pose>& T_world_cam,
                          const std::vector<std::pair<int, int>>& same, const std::vector<std::pair<int, int>>& opposite,
                          const LoopTruthCriteria& c) {
  LoopScores s;
  std::set<int> found, found_opposite;  // later frames with a true detection of each kind
  for (const Loop& l : loops) {
    ++s.accepted;
    const LoopKind kind = classify_loop(T_world_cam, l.earlier, l.later, c);
    if (kind == LoopKind::none) {
      ++s.false_positives;
    } else {
      ++s.true_positives;
      (kind == LoopKind::same_direction ? found : found_opposite).insert(l.later);
    }
  }
  std::set<int> revisits, opposite_revisits;
  for (const auto& p : same) revisits.insert(p.second);
  for (const auto& p : opposite) opposite_revisits.insert(p.second);
  s.revisits = static_cast<int>(revisits.size());
  s.opposite_revisits = static_cast<int>(opposite_revisits.size());
  for (int j : revisits) s.revisits_found += found.count(j) > 0;
  for (int j : opposite_revisits) s.opposite_revisits_found += found_opposite.count(j) > 0;
  return s;
}

}  // namespace nb::place
