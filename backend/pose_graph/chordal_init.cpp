#include "backend/pose_graph/chordal_init.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <unordered_map>
#include <vector>

#include "backend/pose_graph/information.h"
#include "nb/base/error.h"
#include "nb/geometry/so3.h"

namespace nb::posegraph {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

// Indices of the free (non-gauge) nodes in the unknown vector, -1 for gauge nodes.
struct Unknowns {
  std::unordered_map<int, int> index;
  std::vector<int> ids;
  explicit Unknowns(const PoseGraph& g) {
    const std::set<int> gauge = g.gauge();
    for (const auto& [id, T] : g.nodes) {
      index[id] = gauge.count(id) ? -1 : static_cast<int>(ids.size());
      if (!gauge.count(id)) ids.push_back(id);
    }
  }
};

// Adds 3x3 block B at (3a, 3b) when both are unknowns.
void add_block(Triplets& H, int a, int b, const Eigen::Matrix3d& B) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (B(r, c) != 0) H.emplace_back(3 * a + r, 3 * b + c, B(r, c));
}

// Solves the sparse SPD system H x = b (3 unknowns per free node, k right-hand sides).
Eigen::MatrixXd solve(int n, const Triplets& H_triplets, const Eigen::MatrixXd& b, const char* what) {
  Eigen::SparseMatrix<double> H(3 * n, 3 * n);
  H.setFromTriplets(H_triplets.begin(), H_triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
  if (ldlt.info() != Eigen::Success || (ldlt.vectorD().array() <= 0).any())
    fail("chordal initialisation: the ", what, " system is singular (is every node connected to the fixed node?)");
  return ldlt.solve(b);
}

// One linear least-squares problem of the form  sum |x_j - A_ij x_i - c_ij|^2_W  for both steps: the
// rotation rows (A = R_ij^T, W = w I, three right-hand sides) and the translations (A = I).
struct LinearProblem {
  int n;
  Triplets H;
  Eigen::MatrixXd b;
  LinearProblem(int n_unknowns, int rhs) : n(n_unknowns), b(Eigen::MatrixXd::Zero(3 * n_unknowns, rhs)) {}
  // Residual x_j - A x_i - c (3 x rhs for c), weight W; known values of gauge nodes go to b.
  void add(int a, int bj, const Eigen::Matrix3d& A, const Eigen::Matrix3d& W, const Eigen::MatrixXd& c,
           const Eigen::MatrixXd& x_i_known, const Eigen::MatrixXd& x_j_known) {
    // r = x_j - A x_i - c; d r/d x_j = I, d r/d x_i = -A.
    if (a >= 0) {
      add_block(H, a, a, A.transpose() * W * A);
      if (bj < 0) b.middleRows<3>(3 * a) += A.transpose() * W * (x_j_known - c);
    }
    if (bj >= 0) {
      add_block(H, bj, bj, W);
      if (a < 0) b.middleRows<3>(3 * bj) += W * (A * x_i_known + c);
      else b.middleRows<3>(3 * bj) += W * c;
    }
    if (a >= 0 && bj >= 0) {
      add_block(H, a, bj, -A.transpose() * W);
      add_block(H, bj, a, -W * A);
      b.middleRows<3>(3 * a) += -A.transpose() * W * c;
    }
  }
};

}  // namespace

void chordal_initialisation(PoseGraph& graph) {
  graph.validate();
  const Unknowns u(graph);
  const int n = static_cast<int>(u.ids.size());
  if (n == 0) return;

  // Rotations: row r of R_j equals row r of R_i times R_ij, i.e. x_j = R_ij^T x_i with x = (row r)^T;
  // the three rows share one system, so the columns of X (3 per node) are the rows' right-hand sides.
  std::vector<Mat6> omega(graph.edges.size());
  for (size_t k = 0; k < graph.edges.size(); ++k) omega[k] = project_to_psd(graph.edges[k].information);
  LinearProblem rot(n, 3);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    const Edge& e = graph.edges[k];
    const double w = std::max(omega[k].bottomRightCorner<3, 3>().trace() / 3.0, 1e-12);
    const Eigen::Matrix3d R_i_known = graph.nodes.at(e.from).linear().transpose();  // x columns = rows^T
    const Eigen::Matrix3d R_j_known = graph.nodes.at(e.to).linear().transpose();
    rot.add(u.index.at(e.from), u.index.at(e.to), e.T_from_to.linear().transpose(), w * Eigen::Matrix3d::Identity(),
            Eigen::Matrix3d::Zero(), R_i_known, R_j_known);
  }
  const Eigen::MatrixXd X = solve(n, rot.H, rot.b, "rotation");
  for (int k = 0; k < n; ++k)
    graph.nodes[u.ids[k]].linear() = so3::project_to_rotation(X.middleRows<3>(3 * k).transpose());

  // Translations: t_j = t_i + R_i t_ij, weighted by the translation information rotated to the world.
  LinearProblem trans(n, 1);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    const Edge& e = graph.edges[k];
    const Pose& T_i = graph.nodes.at(e.from);
    const Eigen::Matrix3d W = T_i.linear() * omega[k].topLeftCorner<3, 3>() * T_i.linear().transpose() +
                              1e-12 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d c = T_i.linear() * e.T_from_to.translation();
    trans.add(u.index.at(e.from), u.index.at(e.to), Eigen::Matrix3d::Identity(), W, c, T_i.translation(),
              graph.nodes.at(e.to).translation());
  }
  const Eigen::MatrixXd t = solve(n, trans.H, trans.b, "translation");
  for (int k = 0; k < n; ++k) graph.nodes[u.ids[k]].translation() = t.middleRows<3>(3 * k);
}

}  // namespace nb::posegraph
