#pragma once
/// \file
/// Accuracy metrics of a run against ground truth (SPEC §5.1): horizontal error per epoch
/// (truth interpolated at each estimate's time), its RMS / mean / median / max / p95 / CDF,
/// lateral and along-track errors via the road, lane recognition rate, speed and yaw errors,
/// output rate and fix availability. Options reproduce Togashi's "excluding the first and last
/// values" (T §IV-A) and Song's in-tunnel window (S: 7-68 s).

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::geo {
class Road;
}

namespace tagnav::eval {

/// Which epochs are scored.
struct MetricsOptions {
  bool exclude_ends = false;  ///< drop the first and the last estimate (T §IV-A)
  std::optional<std::pair<double, double>> window;  ///< keep estimates with t in [t0, t1] [s]
  /// Nominal output interval [s] for fix availability; 0 = the median interval of the
  /// estimates (needs >= 2 of them).
  double expected_interval_s = 0.0;
  /// Truth samples further apart than this around an estimate make it unscorable [s], > 0.
  double max_truth_gap_s = 1.0;
  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
};

/// Summary statistics of a set of non-negative errors.
struct ErrorStats {
  std::size_t count = 0;
  double rms = 0.0, mean = 0.0, median = 0.0, max = 0.0, p95 = 0.0;  ///< [unit of the errors]
};

/// Statistics (`count` = 0 for an empty input). Percentiles by linear interpolation between
/// order statistics (Hyndman-Fan type 7, as numpy's default).
[[nodiscard]] ErrorStats error_stats(std::vector<double> errors);

/// Linear-interpolation percentile, q in [0, 1], of unsorted values (non-empty).
[[nodiscard]] double percentile(std::vector<double> values, double q);

/// Per scored epoch.
struct EpochError {
  double t = 0.0;
  double horizontal_m = 0.0;  ///< |estimate - truth| horizontally [m]
  bool has_road = false;
  double lateral_m = 0.0;  ///< offset(estimate) - offset(truth), + = left of travel [m]
  double along_m = 0.0;    ///< station(estimate) - station(truth) [m]
  int lane_estimated = -1;
  int lane_true = -1;
  bool has_speed = false;
  double speed_error_mps = 0.0;  ///< |v_est| - speed_true [m/s]
  bool has_yaw = false;
  double yaw_error_rad = 0.0;  ///< wrapped yaw_est - yaw_true [rad]
  int signals_used = 0;
  /// The estimate reports a horizontal covariance that is symmetric positive definite.
  bool has_covariance = false;
  /// Normalised estimation error squared eᵀ P⁻¹ e of the horizontal position (2 degrees of
  /// freedom; expected 2 when the covariance is honest) [-]; 0 without covariance.
  double nees = 0.0;
};

/// Whether a method's reported horizontal covariance matches its errors ([BarShalom01]
/// §5.4): over the scored epochs with a covariance, the mean NEES (expected 2) and the share
/// of epochs whose truth lies inside the reported 95 % ellipse (expected 0.95; below means
/// overconfident, above underconfident).
struct Consistency {
  std::size_t epochs = 0;    ///< scored epochs with a positive-definite covariance
  double nees_mean = 0.0;    ///< mean NEES [-], expected 2
  double nees_median = 0.0;  ///< median NEES [-], expected 2 ln 2 = 1.386
  double coverage_95 = 0.0;  ///< share with NEES <= kNees95, expected 0.95
  std::size_t non_pd = 0;    ///< estimates flagged has_covariance whose matrix is not SPD
};

/// 95 % quantile of the chi-square distribution with 2 degrees of freedom, −2 ln 0.05: the
/// NEES bound of the 95 % ellipse.
inline constexpr double kNees95 = 5.991464547107979;

/// All metrics of one run.
struct Metrics {
  std::size_t estimates_total = 0;   ///< estimates given
  std::size_t epochs_scored = 0;     ///< estimates scored (after options and truth coverage)
  std::size_t outside_truth = 0;     ///< estimates without truth around them (not scored)
  ErrorStats horizontal;             ///< [m]
  ErrorStats lateral_abs;            ///< |lateral| [m], count 0 without road
  ErrorStats along_abs;              ///< |along-track| [m], count 0 without road
  double lateral_bias_m = 0.0;       ///< mean signed lateral error [m]
  double along_bias_m = 0.0;         ///< mean signed along-track error [m]
  std::size_t lane_epochs = 0;       ///< epochs with a true lane and a road
  double lane_rate = 0.0;            ///< share of lane_epochs with the estimated lane right
  ErrorStats speed_abs;              ///< |speed error| [m/s] where the estimate has velocity
  ErrorStats yaw_abs;                ///< |yaw error| [rad] where the estimate has yaw
  double output_rate_hz = 0.0;       ///< scored estimates per second of scored time span
  double expected_interval_s = 0.0;  ///< the interval used for availability [s]
  std::size_t expected_epochs = 0;   ///< output epochs the scored time span should hold
  double fix_availability = 0.0;     ///< epochs_scored / expected_epochs, in [0, 1]
  std::vector<std::pair<double, double>> cdf;  ///< (horizontal error [m], fraction <= it)
  Consistency consistency;  ///< honesty of the reported covariance (count 0 when none)
  /// Scored estimates that used no RFID signal (signals_used = 0): predictions, not fixes.
  /// For an RFID-only method (rfid-ekf, multilateration, togashi) these are epochs without a
  /// fix; for the IMU-driven methods they are dead reckoning between fixes.
  std::size_t epochs_without_signal = 0;
  std::vector<EpochError> per_epoch;
};

/// Scores `estimates` (time-ordered) against `truth` (time-ordered, >= 2 samples for any
/// score). `road` may be null (no lateral/along/lane scores then). Lanes: an estimate's own
/// lane when >= 0, else the lane of its position on the road (estimators/lane_recognition).
[[nodiscard]] Metrics evaluate(const std::vector<estimators::Estimate>& estimates,
                               const std::vector<io::GroundTruthRecord>& truth,
                               const geo::Road* road, const MetricsOptions& options = {});

}  // namespace tagnav::eval
