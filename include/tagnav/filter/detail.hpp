#pragma once
/// \file
/// Helpers shared by the EKF and UKF (angle-aware residuals and state correction).

#include <Eigen/Core>

#include "tagnav/math/angles.hpp"

namespace tagnav::filter::detail {

/// math::wrap_angle, skipping the (comparatively slow) std::remainder when the angle is
/// already in (-pi, pi] — the common case in every filter step.
[[nodiscard]] inline double wrap(double angle_rad) {
  constexpr double kPi = 3.14159265358979323846;
  return (angle_rad > -kPi && angle_rad <= kPi) ? angle_rad : math::wrap_angle(angle_rad);
}

/// Wraps the angle components of a state vector in place.
template <typename Model, typename Derived>
void wrap_state_angles(Eigen::MatrixBase<Derived>& x) {
  for (int i = 0; i < Model::kStateDim; ++i) {
    if (Model::is_angle(i)) x(i) = wrap(x(i));
  }
}

/// a - b with angle components wrapped to (-pi, pi].
template <typename Model, typename DerivedA, typename DerivedB>
[[nodiscard]] typename DerivedA::PlainObject state_difference(
    const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b) {
  typename DerivedA::PlainObject d = a - b;
  for (int i = 0; i < Model::kStateDim; ++i) {
    if (Model::is_angle(i)) d(i) = wrap(d(i));
  }
  return d;
}

/// Wraps the angle rows of a measurement residual in place.
template <typename Measurement, typename Derived>
void wrap_measurement_angles(const Measurement& model, Eigen::MatrixBase<Derived>& residual) {
  for (Eigen::Index row = 0; row < residual.size(); ++row) {
    if (model.is_angle(row)) residual(row) = wrap(residual(row));
  }
}

}  // namespace tagnav::filter::detail
