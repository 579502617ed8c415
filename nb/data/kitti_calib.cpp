#include "nb/data/kitti_calib.h"

#include <Eigen/LU>
#include <iomanip>
#include <ostream>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"
#include "nb/io/line_reader.h"

namespace nb {

PinholeCamera KittiCalib::camera(int i) const {
  const auto& p = P.at(i);
  return {p(0, 0), p(1, 1), p(0, 2), p(1, 2), width, height};
}

Eigen::Vector3d KittiCalib::offset(int i) const { return camera(i).K().inverse() * P.at(i).col(3); }

double KittiCalib::baseline(int i, int j) const { return (offset(i) - offset(j)).norm(); }

KittiCalib read_kitti_calib(const std::string& path, int width, int height) {
  LineReader reader(path);
  KittiCalib calib;
  calib.width = width;
  calib.height = height;
  std::array<bool, 4> seen{};
  std::string line;
  while (reader.next(line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) reader.error("expected 'NAME: values'");
    const std::string key = line.substr(0, colon);
    if (key.size() != 2 || key[0] != 'P' || key[1] < '0' || key[1] > '3') continue;  // Tr, R_rect, ...
    const std::vector<double> v = reader.numbers(line.substr(colon + 1));
    if (v.size() != 12) reader.error(key + ": expected 12 numbers, got " + std::to_string(v.size()));
    const int i = key[1] - '0';
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) calib.P[i](r, c) = v[4 * r + c];
    if (!(calib.P[i](0, 0) > 0 && calib.P[i](1, 1) > 0)) reader.error(key + ": focal lengths must be positive");
    seen[i] = true;
  }
  for (int i = 0; i < 4; ++i)
    if (!seen[i]) fail(path, ": missing P", i);
  return calib;
}

void write_kitti_calib(const std::string& path, const KittiCalib& calib) {
  write_file_atomic(path, [&](std::ostream& os) {
    os << std::scientific << std::setprecision(12);
    for (int i = 0; i < 4; ++i) {
      os << 'P' << i << ':';
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) os << ' ' << calib.P[i](r, c);
      os << '\n';
    }
  });
}

}  // namespace nb
