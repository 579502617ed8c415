// SO(3)/SE(3), Euler and quaternion: round trips near 0 and pi, and Jacobians against numerical derivatives.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nb/geometry/euler.h"
#include "nb/geometry/quaternion.h"
#include "nb/geometry/se3.h"
#include "nb/geometry/so3.h"
#include "nb/geometry/window_edges.h"
#include "support/numerical_jacobian.h"

namespace {
using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d random_axis(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// Angles that exercise the small-angle series, generic angles, and the near-pi branch.
const double kAngles[] = {0.0, 1e-12, 1e-8,        1e-6,        1e-4,        1e-2,        0.5, 1.0,
                          2.0, 3.0,   M_PI - 1e-2, M_PI - 1e-4, M_PI - 1e-6, M_PI - 1e-9, M_PI};

TEST(So3, ExpMatchesAngleAxis) {
  std::mt19937 rng(1);
  for (double a : kAngles) {
    const Vector3d axis = random_axis(rng);
    const Matrix3d expected = Eigen::AngleAxisd(a, axis).toRotationMatrix();
    EXPECT_LT((nb::so3::exp(a * axis) - expected).norm(), 1e-12) << "angle " << a;
  }
}

TEST(So3, LogExpRoundTripNearZeroAndPi) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    for (double a : kAngles) {
      const Vector3d w = a * random_axis(rng);
      const Matrix3d R = nb::so3::exp(w);
      const Vector3d w2 = nb::so3::log(R);
      // At exactly pi, w and -w are the same rotation: compare rotations, and the angle.
      EXPECT_LT((nb::so3::exp(w2) - R).norm(), 1e-9) << "angle " << a;
      EXPECT_NEAR(w2.norm(), a, 1e-7) << "angle " << a;
      if (a < M_PI - 1e-3) {
        EXPECT_LT((w2 - w).norm(), 1e-9) << "angle " << a;
      }
    }
  }
}

TEST(So3, LeftJacobianMatchesNumericalDerivative) {
  // exp(w + d) ~ exp(J_l(w) d) exp(w): J_l = d/dd log(exp(w + d) exp(w)^T) at d = 0.
  std::mt19937 rng(3);
  for (double a : {1e-9, 1e-3, 0.3, 1.5, 2.8}) {
    const Vector3d w = a * random_axis(rng);
    const Matrix3d inv = nb::so3::exp(w).transpose();
    const Matrix3d numeric =
        nb::test::numerical_jacobian<3>([&](const Vector3d& d) { return nb::so3::log(nb::so3::exp(w + d) * inv); });
    EXPECT_LT((nb::so3::left_jacobian(w) - numeric).norm(), 1e-7) << "angle " << a;
    EXPECT_LT((nb::so3::left_jacobian_inverse(w) * nb::so3::left_jacobian(w) - Matrix3d::Identity()).norm(), 1e-10);
  }
}

TEST(So3, ProjectToRotation) {
  std::mt19937 rng(4);
  const Matrix3d R = nb::so3::exp(Vector3d(0.3, -0.2, 1.1));
  const Matrix3d noisy = R + 1e-3 * Matrix3d::Random();
  const Matrix3d P = nb::so3::project_to_rotation(noisy);
  EXPECT_LT((P.transpose() * P - Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(P.determinant(), 1.0, 1e-12);
  EXPECT_LT((P - R).norm(), 5e-3);
}

TEST(Se3, ExpLogRoundTrip) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-5, 5);
  for (double a : kAngles) {
    if (a > M_PI - 1e-3) continue;  // the log is ambiguous at pi
    nb::Vec6 xi;
    xi.head<3>() << u(rng), u(rng), u(rng);
    xi.tail<3>() = a * random_axis(rng);
    EXPECT_LT((nb::se3::log(nb::se3::exp(xi)) - xi).norm(), 1e-8) << "angle " << a;
  }
}

TEST(Se3, ExpOfPureTranslationAndComposition) {
  nb::Vec6 xi = nb::Vec6::Zero();
  xi.head<3>() << 1, 2, 3;
  EXPECT_LT((nb::se3::exp(xi).translation() - Vector3d(1, 2, 3)).norm(), 1e-15);
  // exp(a xi) exp(b xi) = exp((a + b) xi) for a twist.
  xi.tail<3>() << 0.2, -0.4, 0.1;
  const nb::Pose lhs = nb::se3::exp(0.3 * xi) * nb::se3::exp(0.7 * xi);
  EXPECT_LT((lhs.matrix() - nb::se3::exp(xi).matrix()).norm(), 1e-12);
}

TEST(Se3, AdjointMovesTwistsAcrossPoses) {
  nb::Vec6 a, xi;
  a << 0.5, -1.0, 2.0, 0.3, 0.2, -0.7;
  xi << 0.01, 0.02, -0.03, 0.002, -0.001, 0.003;
  const nb::Pose T = nb::se3::exp(a);
  const nb::Vec6 lhs = nb::se3::log(T * nb::se3::exp(xi) * T.inverse());
  EXPECT_LT((lhs - nb::se3::adjoint(T) * xi).norm(), 1e-12);
}

TEST(Se3, PathLengthSumsTheCameraCentresSteps) {
  // Round a 3 x 4 rectangle (perimeter 14) with the camera turning at each corner: the rotation adds nothing.
  std::vector<nb::Pose> T_world_cam;
  const double corners[5][2] = {{0, 0}, {3, 0}, {3, 4}, {0, 4}, {0, 0}};
  for (int k = 0; k < 5; ++k) {
    nb::Pose T = nb::Pose::Identity();
    T.linear() = Eigen::AngleAxisd(k * M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() << corners[k][0], 0, corners[k][1];
    T_world_cam.push_back(T);
  }
  EXPECT_NEAR(nb::se3::path_length_m(T_world_cam), 14.0, 1e-12);
  EXPECT_NEAR(nb::se3::path_length_m(T_world_cam, 3), 7.0, 1e-12);  // the first three poses: 3 + 4
  EXPECT_NEAR(nb::se3::path_length_m(T_world_cam, 99), 14.0, 1e-12);
  EXPECT_EQ(nb::se3::path_length_m({}), 0.0);
}

TEST(WindowEdges, TheEdgeIndexFindsEachEdgeOfTheNetsOrder) {
  for (int n = 2; n <= 6; ++n) {
    const auto edges = nb::pose_edges(n);
    ASSERT_EQ(edges.size(), static_cast<size_t>(n * (n - 1)));
    for (size_t k = 0; k < edges.size(); ++k)
      EXPECT_EQ(nb::pose_edge_index(edges[k].first, edges[k].second, n), static_cast<int>(k)) << "n " << n;
  }
}

TEST(Euler, ConventionIsRxRyRz) {
  const Vector3d e(0.1, -0.2, 0.3);
  const Matrix3d Rx = Eigen::AngleAxisd(0.1, Vector3d::UnitX()).toRotationMatrix();
  const Matrix3d Ry = Eigen::AngleAxisd(-0.2, Vector3d::UnitY()).toRotationMatrix();
  const Matrix3d Rz = Eigen::AngleAxisd(0.3, Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((nb::euler_to_rotation(e) - Rx * Ry * Rz).norm(), 1e-15);
}

TEST(Euler, RoundTrip) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-M_PI, M_PI), v(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (int i = 0; i < 1000; ++i) {
    const Vector3d e(u(rng), v(rng), u(rng));
    EXPECT_LT((nb::rotation_to_euler(nb::euler_to_rotation(e)) - e).norm(), 1e-9);
  }
  for (double small : {0.0, 1e-9, 1e-5}) {
    const Vector3d e(small, -small, small);
    EXPECT_LT((nb::rotation_to_euler(nb::euler_to_rotation(e)) - e).norm(), 1e-14);
  }
}

TEST(Euler, GimbalLockStillReproducesRotation) {
  const Matrix3d R = nb::euler_to_rotation(Vector3d(0.4, M_PI / 2, -0.3));
  EXPECT_LT((nb::euler_to_rotation(nb::rotation_to_euler(R)) - R).norm(), 1e-9);
}

TEST(Quaternion, RoundTripAndCanonicalSign) {
  std::mt19937 rng(7);
  for (double a : kAngles) {
    const Matrix3d R = nb::so3::exp(a * random_axis(rng));
    const Eigen::Vector4d q = nb::rotation_to_quaternion(R);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-14);
    EXPECT_LT((nb::quaternion_to_rotation(q) - R).norm(), 1e-12);
    EXPECT_LT((nb::quaternion_to_rotation(-q) - R).norm(), 1e-12);
  }
  // Unnormalised input is normalised; a 90 degree turn about z.
  const Matrix3d Rz = nb::quaternion_to_rotation(Eigen::Vector4d(0, 0, 2 * std::sin(M_PI / 4), 2 * std::cos(M_PI / 4)));
  EXPECT_LT((Rz - Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix()).norm(), 1e-14);
  EXPECT_THROW(nb::quaternion_to_rotation(Eigen::Vector4d::Zero()), std::invalid_argument);
}

}  // namespace
