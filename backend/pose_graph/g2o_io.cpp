#include "backend/pose_graph/g2o_io.h"

#include <cmath>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>

#include "nb/base/error.h"
#include "nb/geometry/quaternion.h"
#include "nb/io/atomic_file.h"
#include "nb/io/line_reader.h"
#include "nb/io/pose_checks.h"

namespace nb::posegraph {
namespace {

// Integer id from a number token that must be integral.
int as_id(const LineReader& in, double v) {
  if (v != std::floor(v)) in.error("vertex id must be an integer, got " + std::to_string(v));
  if (std::fabs(v) > std::numeric_limits<int>::max())
    in.error("vertex id " + std::to_string(v) + " is out of range (at most " +
             std::to_string(std::numeric_limits<int>::max()) + " in magnitude)");
  return static_cast<int>(v);
}

// The pose at v[at..at+6] (x y z qx qy qz qw); `what` names the vertex or edge in messages.
Pose pose_from(const LineReader& in, const std::vector<double>& v, size_t at, const std::string& what) {
  const Eigen::Vector3d t(v[at], v[at + 1], v[at + 2]);
  const Eigen::Vector4d q(v[at + 3], v[at + 4], v[at + 5], v[at + 6]);
  for (const std::string& problem : {translation_problem(t), quaternion_problem(q)})
    if (!problem.empty()) in.error(what + ": " + problem);
  Pose T = Pose::Identity();
  T.translation() = t;
  T.linear() = quaternion_to_rotation(q);
  return T;
}

// Information that the optimiser can weigh with: every axis constrained (positive diagonal) and no entry
// so large that chi2 overflows or the solve cannot move (1e12 = a sigma of 1e-6 m or rad). Indefinite
// matrices with a positive diagonal are kept: the optimiser projects them to the PSD cone (cubicle.g2o).
void check_information(const LineReader& in, const Mat6& omega, const std::string& what) {
  constexpr double kMaxInformation = 1e12;
  const char* axis[6] = {"x", "y", "z", "qx", "qy", "qz"};
  for (int r = 0; r < 6; ++r) {
    if (!(omega(r, r) > 0))
      in.error(what + ": information diagonal (" + axis[r] + ") = " + std::to_string(omega(r, r)) +
               " must be positive: the matrix is not positive definite");
    for (int c = r; c < 6; ++c)
      if (!(std::fabs(omega(r, c)) <= kMaxInformation)) {
        std::ostringstream os;
        os << what << ": information entry (" << axis[r] << ", " << axis[c] << ") = " << omega(r, c)
           << " is beyond 1e12 (a sigma below 1e-6)";
        in.error(os.str());
      }
  }
}

void put_pose(std::ostream& os, const Pose& T) {
  const Eigen::Vector4d q = rotation_to_quaternion(T.linear());
  const Eigen::Vector3d& t = T.translation();
  os << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q[0] << ' ' << q[1] << ' ' << q[2] << ' ' << q[3];
}

}  // namespace

int G2oReadResult::skipped_total() const {
  int n = 0;
  for (const auto& [tag, count] : skipped) n += count;
  return n;
}

G2oReadResult read_g2o(const std::string& path, int local_window) {
  G2oReadResult result;
  PoseGraph& graph = result.graph;
  LineReader in(path);
  std::string line;
  while (in.next(line)) {
    std::istringstream is(line);
    std::string tag;
    is >> tag;
    std::string rest;
    std::getline(is, rest);
    if (tag == "VERTEX_SE3:QUAT") {
      const std::vector<double> v = in.numbers(rest);
      if (v.size() != 8)
        in.error("VERTEX_SE3:QUAT needs 8 numbers (id x y z qx qy qz qw), got " + std::to_string(v.size()));
      const int id = as_id(in, v[0]);
      if (!graph.nodes.emplace(id, pose_from(in, v, 1, "vertex " + std::to_string(id))).second)
        in.error("duplicate vertex " + std::to_string(id));
    } else if (tag == "EDGE_SE3:QUAT") {
      const std::vector<double> v = in.numbers(rest);
      if (v.size() != 30)
        in.error("EDGE_SE3:QUAT needs 30 numbers (i j x y z qx qy qz qw + 21 information), got " +
                 std::to_string(v.size()));
      Edge e;
      e.from = as_id(in, v[0]);
      e.to = as_id(in, v[1]);
      if (!graph.nodes.count(e.from) || !graph.nodes.count(e.to))
        in.error("edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) + " names an undeclared vertex");
      if (e.from == e.to) in.error("edge connects vertex " + std::to_string(e.from) + " to itself");
      const std::string what = "edge " + std::to_string(e.from) + " -> " + std::to_string(e.to);
      e.T_from_to = pose_from(in, v, 2, what);
      size_t k = 9;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) e.information(r, c) = e.information(c, r) = v[k++];
      check_information(in, e.information, what);
      e.kind = edge_kind_by_ids(e.from, e.to, local_window);
      graph.edges.push_back(e);
    } else if (tag == "FIX") {
      const std::vector<double> v = in.numbers(rest);
      if (v.empty()) in.error("FIX needs at least one vertex id");
      for (double x : v) {
        const int id = as_id(in, x);
        if (!graph.nodes.count(id)) in.error("FIX names undeclared vertex " + std::to_string(id));
        graph.fixed.insert(id);
      }
    } else {
      ++result.skipped[tag];
    }
  }
  if (graph.nodes.empty()) fail(path, ": no VERTEX_SE3:QUAT lines");
  return result;
}

void write_g2o(const std::string& path, const PoseGraph& graph) {
  write_file_atomic(path, [&](std::ostream& os) {
    os << std::setprecision(std::numeric_limits<double>::max_digits10);
    for (const auto& [id, T] : graph.nodes) {
      os << "VERTEX_SE3:QUAT " << id << ' ';
      put_pose(os, T);
      os << '\n';
    }
    for (const Edge& e : graph.edges) {
      os << "EDGE_SE3:QUAT " << e.from << ' ' << e.to << ' ';
      put_pose(os, e.T_from_to);
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) os << ' ' << e.information(r, c);
      os << '\n';
    }
    if (!graph.fixed.empty()) {
      os << "FIX";
      for (int id : graph.fixed) os << ' ' << id;
      os << '\n';
    }
  });
}

}  // namespace nb::posegraph
