#pragma once
/// \file
/// Helpers shared by the EKF and UKF (angle-aware residuals and state correction).

#include <Eigen/Core>
#include <type_traits>

#include "tagnav/math/angles.hpp"

/// Small helpers on the per-step path are forced inline: at -O2 GCC otherwise keeps a few
/// of them (symmetrisation, the substitutions) as calls inside the update, ~10 % of an EKF step.
#if defined(__GNUC__)
#define TAGNAV_FILTER_INLINE [[gnu::always_inline]] inline
#else
#define TAGNAV_FILTER_INLINE inline
#endif

namespace tagnav::filter::detail {

/// Calls f(std::integral_constant<int, I>{}) for I = Begin … End − 1 while f returns true;
/// true when every call did. Unrolls the small fixed-size loops below at compile time, so
/// every matrix index is a constant (the N = 5 factor then lives in registers; as loops
/// with triangular bounds GCC -O2 kept them rolled and zeroed L with `rep stos`).
template <int Begin, int End, typename F>
TAGNAV_FILTER_INLINE bool unrolled_all(F&& f) {
  if constexpr (Begin < End) {
    if (!f(std::integral_constant<int, Begin>{})) return false;
    return unrolled_all<Begin + 1, End>(f);
  } else {
    return true;
  }
}

/// True when every entry of every argument is finite: x·0 is ±0 for a finite x and NaN for
/// ±inf or NaN, so the sum of all products is exactly 0 in the first case and NaN otherwise.
/// One vectorised pass and one comparison, instead of Eigen's allFinite() per matrix (x − x
/// compared with itself entry by entry, with a branch per entry).
template <typename... Mats>
[[nodiscard]] TAGNAV_FILTER_INLINE bool all_finite(const Mats&... mats) {
  return ((mats.derived().array() * 0.0).sum() + ... + 0.0) == 0.0;
}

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

/// Wraps the angle rows of a matrix whose columns are state differences (e.g. sigma-point
/// deviations from a mean), in place: the same values as state_difference() column by column.
template <typename Model, typename Derived>
void wrap_state_angle_rows(Eigen::MatrixBase<Derived>& deviations) {
  for (int i = 0; i < Model::kStateDim; ++i) {
    if (!Model::is_angle(i)) continue;
    for (Eigen::Index c = 0; c < deviations.cols(); ++c) deviations(i, c) = wrap(deviations(i, c));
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
