#include "backend/pose_graph/chordal_init.h"

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "backend/pose_graph/information.h"
#include "backend/pose_graph/relative_pose_error.h"
#include "backend/pose_graph/robust.h"
#include "nb/base/error.h"
#include "nb/geometry/so3.h"

namespace nb::posegraph {
namespace {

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

// One linear least-squares problem of the form  sum |x_j - A_ij x_i - c_ij|^2_W  for both steps: the
// rotation rows (A = R_ij^T, W = w I, Cols = 3 right-hand sides) and the translations (A = I). The
// normal equations are summed per 3x3 block of node pairs (a windowed graph measures each pair in
// several edges), the lower triangle only, which is what the LDLT reads.
template <int Cols>
struct LinearProblem {
  using Rhs = Eigen::Matrix<double, 3, Cols>;
  int n;
  std::vector<Eigen::Matrix3d> diagonal;
  std::unordered_map<int64_t, Eigen::Matrix3d> lower;  // block (r, c), r > c, at key r * n + c
  Eigen::Matrix<double, Eigen::Dynamic, Cols> b;
  explicit LinearProblem(int n_unknowns)
      : n(n_unknowns), diagonal(n_unknowns, Eigen::Matrix3d::Zero()), b(Eigen::MatrixXd::Zero(3 * n_unknowns, Cols)) {}

  void add_off_diagonal(int r, int c, const Eigen::Matrix3d& B) {  // B = H_rc, r != c
    if (r < c) return add_off_diagonal(c, r, B.transpose());
    auto [it, fresh] = lower.try_emplace(int64_t{r} * n + c, B);
    if (!fresh) it->second += B;
  }
  // Residual x_j - A x_i - c, weight W; known values of gauge nodes (index -1) go to b.
  void add(int a, int bj, const Eigen::Matrix3d& A, const Eigen::Matrix3d& W, const Rhs& c, const Rhs& x_i_known,
           const Rhs& x_j_known) {
    // d r/d x_j = I, d r/d x_i = -A.
    if (a >= 0) {
      diagonal[a] += A.transpose() * W * A;
      b.template middleRows<3>(3 * a) -= A.transpose() * W * (bj < 0 ? Rhs(c - x_j_known) : c);
    }
    if (bj >= 0) {
      diagonal[bj] += W;
      b.template middleRows<3>(3 * bj) += W * (a < 0 ? Rhs(A * x_i_known + c) : c);
    }
    if (a >= 0 && bj >= 0) add_off_diagonal(bj, a, -W * A);
  }

  // Solves the sparse SPD system H x = b.
  Eigen::Matrix<double, Eigen::Dynamic, Cols> solve(const char* what) const {
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(6 * diagonal.size() + 9 * lower.size());
    for (int k = 0; k < n; ++k)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c <= r; ++c) triplets.emplace_back(3 * k + r, 3 * k + c, diagonal[k](r, c));
    for (const auto& [key, B] : lower) {
      const int row = static_cast<int>(key / n), col = static_cast<int>(key % n);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) triplets.emplace_back(3 * row + r, 3 * col + c, B(r, c));
    }
    Eigen::SparseMatrix<double> H(3 * n, 3 * n);
    H.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt(H);
    if (ldlt.info() != Eigen::Success || (ldlt.vectorD().array() <= 0).any())
      fail("chordal initialisation: the ", what, " system is singular (is every node connected to the fixed node?)");
    return ldlt.solve(b);
  }
};

// Both linear steps with the (PSD-projected) information `omega`, edges with left_out[k] not used.
void chordal_solve(PoseGraph& graph, const std::vector<Mat6>& omega, const std::vector<bool>& left_out) {
  const Unknowns u(graph);
  const int n = static_cast<int>(u.ids.size());
  if (n == 0) return;
  auto used = [&](size_t k) { return left_out.empty() || !left_out[k]; };

  // Rotations: row r of R_j equals row r of R_i times R_ij, i.e. x_j = R_ij^T x_i with x = (row r)^T;
  // the three rows share one system, so the columns of X (3 per node) are the rows' right-hand sides.
  LinearProblem<3> rot(n);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!used(k)) continue;
    const Edge& e = graph.edges[k];
    const double w = std::max(omega[k].bottomRightCorner<3, 3>().trace() / 3.0, 1e-12);
    const Eigen::Matrix3d R_i_known = graph.nodes.at(e.from).linear().transpose();  // x columns = rows^T
    const Eigen::Matrix3d R_j_known = graph.nodes.at(e.to).linear().transpose();
    rot.add(u.index.at(e.from), u.index.at(e.to), e.T_from_to.linear().transpose(), w * Eigen::Matrix3d::Identity(),
            Eigen::Matrix3d::Zero(), R_i_known, R_j_known);
  }
  const Eigen::MatrixXd X = rot.solve("rotation");
  for (int k = 0; k < n; ++k)
    graph.nodes[u.ids[k]].linear() = so3::project_to_rotation(X.middleRows<3>(3 * k).transpose());

  // Translations: t_j = t_i + R_i t_ij, weighted by the translation information rotated to the world.
  LinearProblem<1> trans(n);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!used(k)) continue;
    const Edge& e = graph.edges[k];
    const Pose& T_i = graph.nodes.at(e.from);
    const Eigen::Matrix3d W =
        T_i.linear() * omega[k].topLeftCorner<3, 3>() * T_i.linear().transpose() + 1e-12 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d c = T_i.linear() * e.T_from_to.translation();
    trans.add(u.index.at(e.from), u.index.at(e.to), Eigen::Matrix3d::Identity(), W, c, T_i.translation(),
              graph.nodes.at(e.to).translation());
  }
  const Eigen::VectorXd t = trans.solve("translation");
  for (int k = 0; k < n; ++k) graph.nodes[u.ids[k]].translation() = t.middleRows<3>(3 * k);
}

// The information projected to the PSD cone; a positive definite one (it has a Cholesky factor: the
// common case, far cheaper to find out than the eigen-decomposition) is its own projection.
std::vector<Mat6> psd_information(const PoseGraph& graph) {
  std::vector<Mat6> omega(graph.edges.size());
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    const Mat6 sym = 0.5 * (graph.edges[k].information + graph.edges[k].information.transpose());
    omega[k] = Eigen::LLT<Mat6>(sym).info() == Eigen::Success ? sym : project_to_psd(sym);
  }
  return omega;
}

}  // namespace

void chordal_initialisation(PoseGraph& graph, const std::vector<bool>& left_out) {
  graph.validate();
  if (!left_out.empty() && left_out.size() != graph.edges.size())
    fail("chordal initialisation: ", left_out.size(), " left-out flags for ", graph.edges.size(), " edges");
  chordal_solve(graph, psd_information(graph), left_out);
}

std::vector<bool> robust_chordal_initialisation(PoseGraph& graph, double reject_chi2, int rounds) {
  graph.validate();
  const std::vector<Mat6> omega = psd_information(graph);
  std::vector<bool> left_out(graph.edges.size(), false);
  std::vector<double> chi2(graph.edges.size(), 0.0);
  chordal_solve(graph, omega, left_out);
  for (int round = 0; round < rounds; ++round) {
    for (size_t k = 0; k < graph.edges.size(); ++k) {
      const Edge& e = graph.edges[k];
      if (e.kind != EdgeKind::loop) continue;
      const Vec6 r = relative_pose_error(e.T_from_to, graph.nodes.at(e.from), graph.nodes.at(e.to));
      chi2[k] = r.dot(omega[k] * r);
    }
    if (!update_rejected_loops(graph.edges, chi2, reject_chi2, left_out)) break;
    chordal_solve(graph, omega, left_out);
  }
  return left_out;
}

}  // namespace nb::posegraph
