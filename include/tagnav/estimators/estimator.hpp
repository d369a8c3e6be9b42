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

/// Accounting of the input: every event is used or rejected with a reason (SPEC §7).
struct RunSummary {
  std::size_t events_used = 0;
  std::map<std::string, std::size_t> rejected;  ///< reason -> count
  std::size_t epochs = 0;                       ///< estimates emitted
  std::size_t epochs_without_fix = 0;           ///< output times where no fix could be made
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
