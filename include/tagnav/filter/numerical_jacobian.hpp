#pragma once
/// \file
/// Central-difference Jacobians, for checking analytic model Jacobians in tests (STYLE.md:
/// every analytic Jacobian against central differences, one shared helper) and for users
/// verifying their own models.
///
/// J(:, j) = (g(x + h e_j) − g(x − h e_j)) / (2h), with h = step · max(1, |x_j|). The error
/// is O(h²) truncation plus O(ε/h) round-off; the default step 1e-6 gives ~1e-9 absolute
/// accuracy for smooth O(1) functions. `wrap_rows` lets the caller wrap angle rows of the
/// output difference (e.g. a yaw output across ±π).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "tagnav/math/angles.hpp"

namespace tagnav::filter {

/// Numerical Jacobian of g: R^n -> R^m at x. `is_angle_row(i)` marks output rows whose
/// differences are wrapped to (-pi, pi].
template <typename Function, typename IsAngleRow>
[[nodiscard]] Eigen::MatrixXd numerical_jacobian(const Function& g, const Eigen::VectorXd& x,
                                                 IsAngleRow is_angle_row, double step = 1e-6) {
  const Eigen::VectorXd g0 = g(x);
  Eigen::MatrixXd J(g0.size(), x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = step * std::max(1.0, std::abs(x(j)));
    Eigen::VectorXd plus = x;
    Eigen::VectorXd minus = x;
    plus(j) += h;
    minus(j) -= h;
    Eigen::VectorXd difference = g(plus) - g(minus);
    for (Eigen::Index i = 0; i < difference.size(); ++i) {
      if (is_angle_row(i)) difference(i) = math::wrap_angle(difference(i));
    }
    J.col(j) = difference / (2.0 * h);
  }
  return J;
}

/// Same, with no angle rows.
template <typename Function>
[[nodiscard]] Eigen::MatrixXd numerical_jacobian(const Function& g, const Eigen::VectorXd& x,
                                                 double step = 1e-6) {
  return numerical_jacobian(
      g, x, [](Eigen::Index) { return false; }, step);
}

}  // namespace tagnav::filter
