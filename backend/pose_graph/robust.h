// Robust kernels (Huber, Cauchy) on whitened edge residuals, with the scale in units of |L^T e|
// (sqrt of the edge chi2), the graduated non-convexity schedule that anneals that scale, and the
// rule that switches outlier loops off and back on.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <ceres/loss_function.h>

#include "backend/pose_graph/pose_graph.h"

namespace nb::posegraph {

enum class RobustKernel { none, huber, cauchy };
enum class RobustOn { loops, all };

RobustKernel parse_robust_kernel(const std::string& name);  // "none", "huber", "cauchy"
std::string robust_kernel_name(RobustKernel kernel);
RobustOn parse_robust_on(const std::string& name);  // "loops", "all"

// The Ceres loss for `kernel` at `scale` (rho applied to |r|^2); nullptr for none.
std::unique_ptr<ceres::LossFunction> make_loss(RobustKernel kernel, double scale);

// Graduated non-convexity: from a drifted start the true loops' residuals are large too, so a
// kernel at its final scale would discard them with the outliers. Start with a scale at which every
// residual is in the quadratic zone (`start`, e.g. the largest initial residual) and divide by
// `factor` per stage down to `target`; the last entry is `target`. A single {target} when start <= target.
// Throws nb::Error for a non-finite start (it would never reach the target).
std::vector<double> annealing_scales(double start, double target, double factor = 4.0);

// One round of loop rejection on the loops' e^T Omega e (chi2[k], read for loop edges only): switches
// off (off[k] = true) the active loops above reject_chi2 that are within a factor 10 of the worst
// active loop, since true loops strained by the outliers fall below the threshold once those are gone,
// and back on the switched-off loops that fit again. Returns whether anything changed.
bool update_rejected_loops(const std::vector<Edge>& edges, const std::vector<double>& chi2, double reject_chi2,
                           std::vector<bool>& off);

}  // namespace nb::posegraph
