#pragma once
/// \file
/// The streaming estimator interface that every method implements (SPEC §2.1 estimators).
/// An estimator consumes time-ordered measurement events and emits time-stamped estimates at
/// its own output rate. The CLI selects one by name (make_estimator in registry.hpp).

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "tagnav/io/records.hpp"

namespace tagnav::io {
struct DatasetMeta;
}
namespace tagnav::site {
class TagDatabase;
}
namespace tagnav::geo {
class Road;
}
namespace tagnav::ranging {
class RangingModel;
}

namespace tagnav::estimators {

/// One output epoch (a row of estimates.csv, docs/dataset-format.md).
struct Estimate {
  double t = 0.0;                                      ///< [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< vehicle centre ENU [m]
  bool has_velocity = false;
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< [ve, vn] [m/s]
  bool has_yaw = false;
  double yaw = 0.0;  ///< [rad]
  bool has_covariance = false;
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< horizontal position [m^2]
  int lane = -1;                                         ///< recognised lane, -1 = none
  double lane_prob = 0.0;                                ///< confidence of `lane` in [0, 1]
  int signals_used = 0;  ///< RFID receptions that contributed to this epoch
};

/// What an estimator may use besides the event stream. References stay valid for the
/// estimator's life.
struct EstimatorContext {
  const io::DatasetMeta* meta = nullptr;           ///< antennas, RSSI unit, sensor info
  const site::TagDatabase* tags = nullptr;         ///< tag positions
  const geo::Road* road = nullptr;                 ///< may be null (no lane recognition then)
  const ranging::RangingModel* ranging = nullptr;  ///< may be null: the method picks its default
};

/// Accounting of the input (SPEC §7): every event fed is counted exactly once, as used,
/// ignored or rejected, so events_used + Σ ignored + Σ rejected = events fed.
struct RunSummary {
  std::size_t events_used = 0;  ///< contributed to the estimate (or to its initialisation)
  /// reason -> count: valid events the method does not use, by design or by configuration
  /// (a sensor the method has no model for, IMU before the filter is initialised, a sensor
  /// switched off in the options). Nothing is wrong with the input.
  std::map<std::string, std::size_t> ignored;
  /// reason -> count: events refused because of what they contain (NaN, unknown tag or
  /// antenna, time going backwards, absurd value, range out of limits, gated outlier).
  std::map<std::string, std::size_t> rejected;
  std::size_t epochs = 0;              ///< estimates emitted
  std::size_t epochs_without_fix = 0;  ///< output times where no fix could be made
  /// Set by a method that never started (no tags, ranges or GNSS fix it could start from and
  /// no `initial:` state): what it lacked, in words for the user. Empty when it started.
  /// `tagnav locate` exits non-zero when it is set (never 0 with 0 estimates).
  std::string not_started_reason;

  /// Σ of the counts of one reason map (ignored or rejected).
  [[nodiscard]] static std::size_t total(const std::map<std::string, std::size_t>& counts) {
    std::size_t sum = 0;
    for (const auto& [reason, count] : counts) sum += count;
    return sum;
  }
  /// events_used + Σ ignored + Σ rejected.
  [[nodiscard]] std::size_t events_accounted() const {
    return events_used + total(ignored) + total(rejected);
  }
};

/// A streaming estimator.
class Estimator {
 public:
  virtual ~Estimator() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  /// Feeds one event; events arrive in non-decreasing time order. Estimates produced by
  /// this call are appended to `out`.
  virtual void process(const io::Event& event, std::vector<Estimate>& out) = 0;
  /// End of input: flushes any pending epoch into `out`.
  virtual void finish(std::vector<Estimate>& out) = 0;
  [[nodiscard]] virtual const RunSummary& summary() const = 0;
};

}  // namespace tagnav::estimators
