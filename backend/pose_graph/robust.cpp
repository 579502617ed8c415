#include "backend/pose_graph/robust.h"

#include <algorithm>
#include <cmath>

#include "nb/base/error.h"

namespace nb::posegraph {

RobustKernel parse_robust_kernel(const std::string& name) {
  if (name == "none") return RobustKernel::none;
  if (name == "huber") return RobustKernel::huber;
  if (name == "cauchy") return RobustKernel::cauchy;
  fail("unknown robust kernel '", name, "' (none, huber, cauchy)");
}

std::string robust_kernel_name(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::huber:
      return "huber";
    case RobustKernel::cauchy:
      return "cauchy";
    default:
      return "none";
  }
}

RobustOn parse_robust_on(const std::string& name) {
  if (name == "loops") return RobustOn::loops;
  if (name == "all") return RobustOn::all;
  fail("unknown robust-on edge set '", name, "' (loops, all)");
}

std::unique_ptr<ceres::LossFunction> make_loss(RobustKernel kernel, double scale) {
  if (!(scale > 0)) fail("robust scale must be positive, got ", scale);
  switch (kernel) {
    case RobustKernel::huber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case RobustKernel::cauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    default:
      return nullptr;
  }
}

std::vector<double> annealing_scales(double start, double target, double factor) {
  if (!(factor > 1)) fail("annealing factor must be > 1, got ", factor);
  if (!std::isfinite(start)) fail("annealing needs a finite start scale, got ", start);
  std::vector<double> scales;
  for (double s = start; s > target * factor; s /= factor) scales.push_back(s);
  scales.push_back(target);
  return scales;
}

bool update_rejected_loops(const std::vector<Edge>& edges, const std::vector<double>& chi2, double reject_chi2,
                           std::vector<bool>& off) {
  double worst = 0;
  for (size_t k = 0; k < edges.size(); ++k)
    if (edges[k].kind == EdgeKind::loop && !off[k]) worst = std::max(worst, chi2[k]);
  bool changed = false;
  for (size_t k = 0; k < edges.size(); ++k) {
    if (edges[k].kind != EdgeKind::loop) continue;
    const bool next = off[k] ? chi2[k] > reject_chi2 : chi2[k] > reject_chi2 && chi2[k] >= 0.1 * worst;
    changed |= next != off[k];
    off[k] = next;
  }
  return changed;
}

}  // namespace nb::posegraph
