#pragma once
/// \file
/// What the EKF and UKF measurement updates share about the size of a stacked measurement:
/// the Eigen types of an update of `Rows` rows (an exact compile-time size for the small
/// stacks that occur every step, a fixed capacity on the stack up to kMaxStackRows, or
/// heap-sized), the choice between them, the small dense Cholesky factorisation and solves
/// the updates use on those types, and the gate on the stacked innovation.

#include <Eigen/Core>
#include <cmath>
#include <type_traits>

#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/detail.hpp"
#include "tagnav/filter/gating.hpp"
#include "tagnav/filter/types.hpp"

namespace tagnav::filter::detail {

/// Stacks of 1 .. kMaxExactRows rows get exact fixed-size temporaries (every product,
/// factorisation and solve unrolled at compile time): the Song filters' per-step stacks
/// (wheel; wheel + compass; 2–4 ranges + wheel + compass) all fit.
inline constexpr int kMaxExactRows = 6;

#ifndef TAGNAV_FILTER_EXACT_ROWS
/// 1 (default): the exact-size update paths above. 0: every stack up to kMaxStackRows takes
/// the fixed-capacity path (same arithmetic on run-time sizes; results equal to rounding), so
/// each update call site instantiates 2 variants instead of 8. The CMake option
/// TAGNAV_FILTER_EXACT_ROWS sets it for the estimators (OFF under TAGNAV_SANITIZE, where the
/// exact-size instantiations dominated the build: docs/performance.md, "Build time").
#define TAGNAV_FILTER_EXACT_ROWS 1
#endif
/// Whether with_row_capacity dispatches to the exact sizes (TAGNAV_FILTER_EXACT_ROWS).
inline constexpr bool kExactRows = TAGNAV_FILTER_EXACT_ROWS != 0;

/// Eigen storage order for a Rows × Cols matrix (a single row must be row-major).
template <int Rows, int Cols>
inline constexpr int kStorage = (Rows == 1 && Cols != 1) ? Eigen::RowMajor : Eigen::ColMajor;

/// Temporaries of one update over an N-dimensional state with `Rows` rows (Eigen::Dynamic:
/// chosen at run time, at most MaxRows; MaxRows == Rows for an exact size).
template <int N, int Rows, int MaxRows>
struct UpdateTypes {
  using RowVector = Eigen::Matrix<double, Rows, 1, 0, MaxRows, 1>;  // z, innovation
  using RowMatrix = Eigen::Matrix<double, Rows, Rows, 0, MaxRows, MaxRows>;
  /// rows × Cols: the Jacobian H (Cols = N) or the sigma points' predictions (Cols = 2N + 1).
  template <int Cols>
  using RowsBy = Eigen::Matrix<double, Rows, Cols, kStorage<MaxRows, Cols>, MaxRows, Cols>;
  using Gain = Eigen::Matrix<double, N, Rows, kStorage<N, MaxRows>, N, MaxRows>;  // K, P_xz
};

/// Calls impl(std::integral_constant<int, Rows>{}, std::integral_constant<int, MaxRows>{}):
/// with an exact size for 1 .. kMaxExactRows rows (when kExactRows) and with the stack
/// capacity up to kMaxStackRows when the model has the in-place interface (InPlace,
/// concepts.hpp), otherwise with Eigen::Dynamic for both (heap-sized temporaries).
template <bool InPlace, typename Impl>
UpdateResult with_row_capacity(Eigen::Index rows, Impl&& impl) {
  using Dynamic = std::integral_constant<int, Eigen::Dynamic>;
  if constexpr (InPlace && kExactRows) {
    switch (rows) {
      case 1:
        return impl(std::integral_constant<int, 1>{}, std::integral_constant<int, 1>{});
      case 2:
        return impl(std::integral_constant<int, 2>{}, std::integral_constant<int, 2>{});
      case 3:
        return impl(std::integral_constant<int, 3>{}, std::integral_constant<int, 3>{});
      case 4:
        return impl(std::integral_constant<int, 4>{}, std::integral_constant<int, 4>{});
      case 5:
        return impl(std::integral_constant<int, 5>{}, std::integral_constant<int, 5>{});
      case 6:
        static_assert(kMaxExactRows == 6, "one case per exact size");
        return impl(std::integral_constant<int, 6>{}, std::integral_constant<int, 6>{});
      default:
        break;
    }
  }
  if constexpr (InPlace) {
    if (rows <= kMaxStackRows) return impl(Dynamic{}, std::integral_constant<int, kMaxStackRows>{});
  }
  return impl(Dynamic{}, Dynamic{});
}

/// Whether measured values of type DerivedZ (a vector expression) can have `Rows` rows: false
/// only when both sizes are fixed and differ (that update is then a dimension mismatch).
template <int Rows, typename DerivedZ>
inline constexpr bool kRowsFit =
    Rows == Eigen::Dynamic || DerivedZ::SizeAtCompileTime == Eigen::Dynamic ||
    DerivedZ::SizeAtCompileTime == Rows;

/// dst = src entry by entry, for the diagnostics copies of small fixed-size temporaries into
/// the heap-sized UpdateDiagnostics members: GCC 12 at -O2 reports a false array-bounds error for
/// Eigen's vectorised assignment from a 1 × 1 source.
template <typename Dst, typename Src>
void copy_entries(Dst& dst, const Src& src) {
  dst.resize(src.rows(), src.cols());
  for (Eigen::Index j = 0; j < src.cols(); ++j) {
    for (Eigen::Index i = 0; i < src.rows(); ++i) dst(i, j) = src(i, j);
  }
}

/// An UpdateResult with only its status set.
[[nodiscard]] inline UpdateResult result_with(UpdateStatus status) {
  UpdateResult result;
  result.status = status;
  return result;
}

/// (A + A^T)/2 in place, entry by entry over the lower triangle: the same arithmetic as
/// math::symmetrise (0.5 · (a_ij + a_ji), bit for bit) without its temporary.
template <typename Mat>
TAGNAV_FILTER_INLINE void symmetrise(Mat& A) {
  const Eigen::Index n = A.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double v = 0.5 * (A(i, j) + A(j, i));
      A(i, j) = v;
      A(j, i) = v;
    }
  }
}

/// Lower Cholesky factor of a small SPD matrix S (S = L L^T), written to the lower triangle
/// of L (L must have S's size; its strict upper triangle is left as it was and never read),
/// with the reciprocals 1 / L(j, j) in inv_diag (size m): the substitutions below multiply by
/// them, one division per row instead of one per entry (divisions dominate these tiny solves).
/// Only the lower triangle of S is read. The column-by-column recurrence of Eigen's unblocked
/// LLT, on compile-time sizes where S has them. False (L unspecified) when a pivot is not
/// positive or not finite, e.g. S not positive-definite or containing NaN.
template <typename MatS, typename MatL, typename VecD>
[[nodiscard]] TAGNAV_FILTER_INLINE bool small_cholesky(const MatS& S, MatL& L, VecD& inv_diag) {
  const Eigen::Index m = S.rows();
  for (Eigen::Index j = 0; j < m; ++j) {
    double pivot = S(j, j);
    for (Eigen::Index k = 0; k < j; ++k) pivot -= L(j, k) * L(j, k);
    if (!(pivot > 0.0) || !std::isfinite(pivot)) return false;
    const double d = std::sqrt(pivot);
    const double inv_d = 1.0 / d;
    L(j, j) = d;
    inv_diag(j) = inv_d;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double v = S(i, j);
      for (Eigen::Index k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
      L(i, j) = v * inv_d;
    }
  }
  return true;
}

/// Solves L Y = B in place (B becomes Y; forward substitution), L and inv_diag from
/// small_cholesky.
template <typename MatL, typename VecD, typename MatB>
TAGNAV_FILTER_INLINE void forward_substitute(const MatL& L, const VecD& inv_diag, MatB& B) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index c = 0; c < B.cols(); ++c) {
    for (Eigen::Index i = 0; i < m; ++i) {
      double v = B(i, c);
      for (Eigen::Index k = 0; k < i; ++k) v -= L(i, k) * B(k, c);
      B(i, c) = v * inv_diag(i);
    }
  }
}

/// Solves L^T X = Y in place (Y becomes X; back substitution).
template <typename MatL, typename VecD, typename MatB>
TAGNAV_FILTER_INLINE void backward_substitute(const MatL& L, const VecD& inv_diag, MatB& B) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index c = 0; c < B.cols(); ++c) {
    for (Eigen::Index i = m - 1; i >= 0; --i) {
      double v = B(i, c);
      for (Eigen::Index k = i + 1; k < m; ++k) v -= L(k, i) * B(k, c);
      B(i, c) = v * inv_diag(i);
    }
  }
}

/// y^T S^-1 y from the factor of S: |L^-1 y|² (solve, don't invert).
template <typename MatL, typename VecD, typename VecY>
[[nodiscard]] TAGNAV_FILTER_INLINE double small_mahalanobis_squared(const MatL& L,
                                                                    const VecD& inv_diag, VecY w) {
  forward_substitute(L, inv_diag, w);
  return w.squaredNorm();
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
