#include "nb/data/kitti_calib.h"

#include <Eigen/LU>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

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

namespace {

// What is wrong with P as a rectified projection K [I | t] (K = [fx 0 cx; 0 fy cy; 0 0 1], the form
// camera() and offset() assume), or "". The numbers are finite (LineReader); each test is still written
// so that NaN fails it.
std::string projection_problem(const Eigen::Matrix<double, 3, 4>& P) {
  // Pixels: focal lengths and principal points of any real camera (1e-3 still admits normalised units);
  // a focal length of 1e-300 would make K^-1, and so the stereo offsets, overflow.
  constexpr double kMin = 1e-3, kMax = 1e6;
  if (!(P(0, 0) >= kMin && P(1, 1) >= kMin && P(0, 0) <= kMax && P(1, 1) <= kMax)) {
    std::ostringstream os;
    os << "focal lengths fx = " << P(0, 0) << ", fy = " << P(1, 1) << " must lie in [1e-3, 1e6]";
    return os.str();
  }
  if (!(std::fabs(P(0, 2)) <= kMax && std::fabs(P(1, 2)) <= kMax)) return "principal point beyond 1e6 px";
  const double tol = 1e-6;
  if (!(std::fabs(P(0, 1)) <= tol * P(0, 0) && std::fabs(P(1, 0)) <= tol * P(1, 1) && std::fabs(P(2, 0)) <= tol &&
        std::fabs(P(2, 1)) <= tol && std::fabs(P(2, 2) - 1) <= tol))
    return "the left 3x3 block must be K = [fx 0 cx; 0 fy cy; 0 0 1] (a rectified camera)";
  if (!(P.col(3).cwiseAbs().maxCoeff() <= kMax * 1e3)) return "4th column beyond 1e9";
  return "";
}

}  // namespace

KittiCalib read_kitti_calib(const std::string& path, int width, int height) {
  LineReader reader(path);
  KittiCalib calib;
  calib.width = width;
  calib.height = height;
  std::array<int, 4> line_of{};  // 0: not seen yet
  std::string line;
  while (reader.next(line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) reader.error("expected 'NAME: values'");
    const std::string key = line.substr(0, colon);
    if (key.size() != 2 || key[0] != 'P' || key[1] < '0' || key[1] > '3') continue;  // Tr, R_rect, ...
    const std::vector<double> v = reader.numbers(line.substr(colon + 1));
    if (v.size() != 12) reader.error(key + ": expected 12 numbers, got " + std::to_string(v.size()));
    const int i = key[1] - '0';
    if (line_of[i]) reader.error(key + ": given twice (first on line " + std::to_string(line_of[i]) + ")");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) calib.P[i](r, c) = v[4 * r + c];
    const std::string problem = projection_problem(calib.P[i]);
    if (!problem.empty()) reader.error(key + ": " + problem);
    line_of[i] = reader.line_number();
  }
  for (int i = 0; i < 4; ++i)
    if (!line_of[i]) fail(path, ": missing P", i);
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
