// Edge information matrices: projection of non-PSD matrices to the PSD cone, and the whitening
// factor L^T of Omega = L L^T so that |L^T e|^2 = e^T Omega e.
#pragma once
#include "nb/geometry/se3.h"

namespace nb::posegraph {

struct PoseGraph;

// True when the smallest eigenvalue is >= -1e-12 of the largest magnitude (round-off tolerance).
bool is_positive_semidefinite(const Mat6& omega);
// Nearest PSD matrix in the Frobenius norm: symmetrise, clamp negative eigenvalues to zero.
Mat6 project_to_psd(const Mat6& omega);
// Projects every non-PSD edge information in place; returns how many were projected.
int project_information_to_psd(PoseGraph& graph);
// W = L^T with Omega = L L^T: the Cholesky factor when Omega is positive definite, else the
// symmetric square root of the PSD part (still W^T W = Omega for PSD input).
Mat6 whitening_factor(const Mat6& omega);

}  // namespace nb::posegraph
