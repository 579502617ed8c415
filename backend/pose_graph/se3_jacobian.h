// Jacobians of SE(3) on [rho; phi] twists (Barfoot's Q block), left and right, and their inverses:
// exp(xi + d) ~ exp(J_l(xi) d) exp(xi) ~ exp(xi) exp(J_r(xi) d), with J_r(xi) = J_l(-xi).
#pragma once
#include "nb/geometry/se3.h"

namespace nb::posegraph {

Mat6 se3_left_jacobian(const Vec6& xi);
Mat6 se3_left_jacobian_inverse(const Vec6& xi);
inline Mat6 se3_right_jacobian(const Vec6& xi) { return se3_left_jacobian(-xi); }
inline Mat6 se3_right_jacobian_inverse(const Vec6& xi) { return se3_left_jacobian_inverse(-xi); }

}  // namespace nb::posegraph
