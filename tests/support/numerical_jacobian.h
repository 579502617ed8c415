// Central-difference Jacobians for tests: the independent reference that analytic derivatives are checked against.
#pragma once
#include <Eigen/Core>
#include <type_traits>

namespace nb::test {

// d f / d d at d = 0 for a step d of N numbers, column k = (f(h e_k) - f(-h e_k)) / 2h. `f` maps an
// Eigen::Matrix<double, N, 1> to a fixed-size vector; the step is whatever the caller perturbs with
// (a tangent twist applied as T exp(d), or ambient parameters added to a point).
template <int N, typename F>
auto numerical_jacobian(const F& f, double h = 1e-6) {
  using Step = Eigen::Matrix<double, N, 1>;
  using Value = std::decay_t<decltype(f(Step::Zero()).eval())>;  // a plain vector, also for expressions
  Eigen::Matrix<double, Value::RowsAtCompileTime, N> J;
  for (int k = 0; k < N; ++k) {
    Step d = Step::Zero();
    d[k] = h;
    const Value plus = f(d), minus = f(-d);
    J.col(k) = (plus - minus) / (2 * h);
  }
  return J;
}

}  // namespace nb::test
