#include "nb/io/pose_checks.h"

#include <cmath>
#include <sstream>

#include <Eigen/LU>

namespace nb {
namespace {

std::string text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

std::string rotation_problem(const Eigen::Matrix3d& R) {
  if (!R.allFinite()) return "rotation has a non-finite entry";
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(off <= 1e-3)) return "rotation is not orthonormal (|R^T R - I| = " + text(off) + ")";
  if (R.determinant() < 0) return "rotation is a reflection (det = " + text(R.determinant()) + ")";
  return "";
}

std::string quaternion_problem(const Eigen::Vector4d& q) {
  if (!q.allFinite()) return "quaternion has a non-finite entry";
  const double n = q.norm();
  if (n == 0) return "quaternion has zero norm";
  if (!(std::fabs(n - 1) <= 1e-3)) return "quaternion norm " + text(n) + " is not 1";
  return "";
}

std::string translation_problem(const Eigen::Vector3d& t) {
  if (!t.allFinite()) return "translation has a non-finite entry";
  if (!(t.cwiseAbs().maxCoeff() <= kMaxCoordinate))
    return "translation " + text(t.cwiseAbs().maxCoeff()) + " m is beyond " + text(kMaxCoordinate) + " m";
  return "";
}

}  // namespace nb
