#pragma once
/// \file
/// Helpers shared by the EKF and UKF (angle-aware residuals and state correction).

#include <Eigen/Core>

#include "tagnav/math/angles.hpp"

namespace tagnav::filter::detail {

/// Wraps the angle components of a state vector in place.
template <typename Model, typename Derived>
void wrap_state_angles(Eigen::MatrixBase<Derived>& x) {
  for (int i = 0; i < Model::kStateDim; ++i) {
    if (Model::is_angle(i)) x(i) = math::wrap_angle(x(i));
  }
}

/// a - b with angle components wrapped to (-pi, pi].
template <typename Model, typename DerivedA, typename DerivedB>
[[nodiscard]] typename DerivedA::PlainObject state_difference(
    const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b) {
  typename DerivedA::PlainObject d = a - b;
  for (int i = 0; i < Model::kStateDim; ++i) {
    if (Model::is_angle(i)) d(i) = math::wrap_angle(d(i));
  }
  return d;
}

/// Wraps the angle rows of a measurement residual in place.
template <typename Measurement>
void wrap_measurement_angles(const Measurement& model, Eigen::VectorXd& residual) {
  for (Eigen::Index row = 0; row < residual.size(); ++row) {
    if (model.is_angle(row)) residual(row) = math::wrap_angle(residual(row));
  }
}

}  // namespace tagnav::filter::detail
