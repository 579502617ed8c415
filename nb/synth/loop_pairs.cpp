#include "nb/synth/loop_pairs.h"

#include <cmath>
#include <ostream>

#include "nb/io/atomic_file.h"
#include "nb/io/line_reader.h"

namespace nb::synth {

std::vector<LoopPair> find_loop_pairs(const std::vector<Pose>& T_world_cam, const LoopCriteria& c, bool opposite) {
  const double max_d = opposite ? c.opposite_max_distance : c.max_distance;
  const double cos_limit = std::cos((opposite ? c.opposite_min_angle_deg : c.max_angle_deg) * M_PI / 180);
  std::vector<LoopPair> pairs;
  for (size_t j = 0; j < T_world_cam.size(); ++j) {
    const Eigen::Vector3d pj = T_world_cam[j].translation(), zj = T_world_cam[j].linear().col(2);
    for (size_t i = 0; i + c.min_gap <= j; ++i) {
      if ((T_world_cam[i].translation() - pj).squaredNorm() > max_d * max_d) continue;
      const double cos_angle = zj.dot(T_world_cam[i].linear().col(2));
      if (opposite ? cos_angle <= cos_limit : cos_angle >= cos_limit) pairs.push_back({i, j});
    }
  }
  return pairs;
}

void write_loop_pairs(const std::string& path, const std::vector<LoopPair>& pairs) {
  write_file_atomic(path, [&](std::ostream& os) {
    for (const LoopPair& p : pairs) os << p.i << ' ' << p.j << '\n';
  });
}

std::vector<LoopPair> read_loop_pairs(const std::string& path) {
  LineReader reader(path);
  std::vector<LoopPair> pairs;
  std::string line;
  while (reader.next(line)) {
    const std::vector<double> v = reader.numbers(line);
    if (v.size() != 2) reader.error("expected 'i j', got " + std::to_string(v.size()) + " numbers");
    if (v[0] < 0 || v[1] <= v[0] || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
      reader.error("expected frame indices 0 <= i < j");
    pairs.push_back({static_cast<size_t>(v[0]), static_cast<size_t>(v[1])});
  }
  return pairs;
}

}  // namespace nb::synth
