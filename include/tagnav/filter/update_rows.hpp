#pragma once
/// \file
/// What the EKF and UKF measurement updates share about the size of a stacked measurement:
/// the Eigen types of an update of at most MaxRows rows (fixed capacity on the stack for
/// kMaxStackRows, heap-sized for Eigen::Dynamic), the choice between them, and the gate on
/// the stacked innovation.

#include <Eigen/Core>
#include <type_traits>

#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/gating.hpp"
#include "tagnav/filter/types.hpp"

namespace tagnav::filter::detail {

/// Temporaries of one update over an N-dimensional state with at most MaxRows rows.
template <int N, int MaxRows>
struct UpdateTypes {
  using RowVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, MaxRows, 1>;  // z, innovation
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MaxRows, MaxRows>;
  /// rows × Cols: the Jacobian H (Cols = N) or the sigma points' predictions (Cols = 2N + 1).
  template <int Cols>
  using RowsBy = Eigen::Matrix<double, Eigen::Dynamic, Cols, 0, MaxRows, Cols>;
  using Gain = Eigen::Matrix<double, N, Eigen::Dynamic, 0, N, MaxRows>;  // K, P_xz
};

/// Calls impl(std::integral_constant<int, MaxRows>{}) with the stack capacity when the model
/// has the in-place interface (InPlace, concepts.hpp) and `rows` fits in it, otherwise with
/// Eigen::Dynamic (heap-sized temporaries).
template <bool InPlace, typename Impl>
UpdateResult with_row_capacity(Eigen::Index rows, Impl&& impl) {
  if constexpr (InPlace) {
    if (rows <= kMaxStackRows) return impl(std::integral_constant<int, kMaxStackRows>{});
  }
  return impl(std::integral_constant<int, Eigen::Dynamic>{});
}

/// The chi-square gate on an update of `rows` rows whose result.nis is set: records the
/// threshold and, beyond it, marks the result kGated and returns true (the caller returns the
/// result without applying it). False when the gate is off or passed.
inline bool gated(const ChiSquareGate& gate, Eigen::Index rows, UpdateResult& result) {
  if (!gate.enabled()) return false;
  result.gate_threshold = gate.threshold(static_cast<int>(rows));
  if (!(result.nis > result.gate_threshold)) return false;
  result.status = UpdateStatus::kGated;
  return true;
}

}  // namespace tagnav::filter::detail
