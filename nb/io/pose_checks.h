// Plausibility of poses read from files, shared by the trajectory and g2o readers: what is wrong with
// a rotation, quaternion or translation, or "" when it is usable. Checked on read so that no metric or
// solve downstream turns a corrupt number into a silent NaN or inf.
#pragma once
#include <string>

#include <Eigen/Core>

namespace nb {

// Coordinates beyond this (metres) are a corrupt file: their squares are what ATE and chi2 sum up.
constexpr double kMaxCoordinate = 1e9;

// Orthonormal to 1e-3 (files written with 4 significant digits pass) with determinant +1.
std::string rotation_problem(const Eigen::Matrix3d& R);
// Finite with a norm within 1e-3 of 1 (files keep ~6 digits; g2o and TUM store unit quaternions).
std::string quaternion_problem(const Eigen::Vector4d& q_xyzw);
// Finite and within kMaxCoordinate.
std::string translation_problem(const Eigen::Vector3d& t);

}  // namespace nb
