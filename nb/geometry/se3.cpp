#include "nb/geometry/se3.h"

#include <algorithm>

#include "nb/geometry/so3.h"

namespace nb::se3 {

Pose exp(const Vec6& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  Pose T = Pose::Identity();
  T.linear() = so3::exp(phi);
  T.translation() = so3::left_jacobian(phi) * rho;
  return T;
}

Vec6 log(const Pose& T) {
  Vec6 xi;
  const Eigen::Vector3d phi = so3::log(T.linear());
  xi.head<3>() = so3::left_jacobian_inverse(phi) * T.translation();
  xi.tail<3>() = phi;
  return xi;
}

Pose from_matrix(const Eigen::Matrix4d& M) {
  Pose T = Pose::Identity();
  T.linear() = M.topLeftCorner<3, 3>();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

Mat6 adjoint(const Pose& T) {
  Mat6 A = Mat6::Zero();
  const Eigen::Matrix3d& R = T.linear();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = so3::hat(T.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

std::vector<Pose> relative_to_first(std::vector<Pose> T_world_cam) {
  if (T_world_cam.empty()) return T_world_cam;
  const Pose T_first_world = T_world_cam.front().inverse();
  for (Pose& T : T_world_cam) T = T_first_world * T;
  return T_world_cam;
}

double path_length_m(const std::vector<Pose>& T_world_cam, size_t frames) {
  const size_t n = frames > 0 ? std::min(frames, T_world_cam.size()) : T_world_cam.size();
  double length = 0;
  for (size_t i = 1; i < n; ++i) length += (T_world_cam[i].translation() - T_world_cam[i - 1].translation()).norm();
  return length;
}

}  // namespace nb::se3
