#pragma once
/// \file
/// Value types shared by the filters: fixed-size state types, statuses and per-call results
/// with diagnostics (tier-3 numerical events, STYLE.md "Errors"). Nothing is dropped
/// silently: every predict/update returns what happened.

#include <Eigen/Core>
#include <optional>
#include <string_view>

namespace tagnav::filter {

/// Column vector of fixed size N.
template <int N>
using Vector = Eigen::Matrix<double, N, 1>;
/// N x N matrix.
template <int N>
using Matrix = Eigen::Matrix<double, N, N>;
/// Measurement Jacobian: variable number of rows (stacked measurements), N state columns.
template <int N>
using MeasurementJacobian = Eigen::Matrix<double, Eigen::Dynamic, N>;

/// Outcome of a time update.
enum class PredictStatus {
  kOk,                  ///< state and covariance propagated
  kNegativeDt,          ///< dt < 0 or not finite: nothing changed
  kNotFinite,           ///< propagation produced NaN/Inf: nothing changed
  kCholeskyFailed,      ///< UKF: P has no Cholesky factor (not SPD): nothing changed
  kNotPositiveDefinite  ///< propagated covariance failed the SPD check: nothing changed
};

/// Outcome of a measurement update. The filter is unchanged unless status == kOk.
enum class UpdateStatus {
  kOk,                             ///< update applied
  kEmpty,                          ///< zero measurement rows: nothing to do
  kDimensionMismatch,              ///< z, h(x), R or H sizes disagree
  kNotFinite,                      ///< z, R, h(x) or H contains NaN/Inf
  kGated,                          ///< NIS above the chi-square gate: rejected
  kInnovationNotPositiveDefinite,  ///< S = H P H^T + R (or P_ZZ) has no Cholesky factor
  kCholeskyFailed,                 ///< UKF: P has no Cholesky factor for the sigma points
  kCovarianceNotPositiveDefinite   ///< updated P failed the SPD check
};

/// The innovation of one measurement update and its covariance (EkfOptions::diagnostics,
/// UkfOptions::diagnostics).
struct UpdateDiagnostics {
  Eigen::VectorXd innovation;             ///< z - h(x) (angle rows wrapped to (-pi, pi])
  Eigen::MatrixXd innovation_covariance;  ///< S [measurement units^2]
};

/// Diagnostics of one measurement update.
struct UpdateResult {
  UpdateStatus status = UpdateStatus::kEmpty;
  /// The innovation and S, when the filter was asked for them (options `diagnostics`); an
  /// update without them constructs and destroys no Eigen object (two empty Eigen members
  /// cost two calls of free per update, issue 17).
  std::optional<UpdateDiagnostics> diagnostics;
  double nis = 0.0;             ///< normalised innovation squared y^T S^-1 y (0 if not computed)
  double gate_threshold = 0.0;  ///< chi-square gate used (0 = gating off)
  [[nodiscard]] bool applied() const noexcept { return status == UpdateStatus::kOk; }
  [[nodiscard]] bool gated() const noexcept { return status == UpdateStatus::kGated; }
};

/// Diagnostics of one time update.
struct PredictResult {
  PredictStatus status = PredictStatus::kOk;
  [[nodiscard]] bool ok() const noexcept { return status == PredictStatus::kOk; }
};

/// Short names for run summaries ("gated", "innovation not positive-definite", ...).
[[nodiscard]] std::string_view to_string(PredictStatus status);
[[nodiscard]] std::string_view to_string(UpdateStatus status);

}  // namespace tagnav::filter
