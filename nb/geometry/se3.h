// SE(3) on Eigen: poses as Eigen::Isometry3d, with exp/log on 6-vectors ordered [translation; rotation].
// The translation-first order matches g2o's information matrices.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace nb {

using Pose = Eigen::Isometry3d;  // T_a_b: maps points in frame b into frame a
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

namespace se3 {

// T = exp(xi), xi = [rho; phi]; t = J_l(phi) rho.
Pose exp(const Vec6& xi);
// Inverse of exp: [J_l(phi)^-1 t; log(R)].
Vec6 log(const Pose& T);
// Pose from the top 3x4 block of a 4x4 matrix (no re-orthonormalisation).
Pose from_matrix(const Eigen::Matrix4d& M);
// Adjoint of T acting on [rho; phi] twists: Ad_T xi = log(T exp(xi) T^-1).
Mat6 adjoint(const Pose& T);
// Relative pose T_a_b = T_world_a^-1 T_world_b.
inline Pose between(const Pose& T_world_a, const Pose& T_world_b) { return T_world_a.inverse() * T_world_b; }
// A trajectory T_world_cam re-expressed in its first camera's frame (the first pose becomes the identity).
std::vector<Pose> relative_to_first(std::vector<Pose> T_world_cam);
// Driven distance: the sum of the camera centres' steps over the first `frames` poses (0: all of them).
double path_length_m(const std::vector<Pose>& T_world_cam, size_t frames = 0);

}  // namespace se3
}  // namespace nb
