#pragma once
/// \file
/// The Song methods on the event pipeline (event_pipeline.hpp): converts the resolved RFID
/// readings (RSSI -> range) and ranging-radio distances into song::RangeObservation, keeps
/// the recent ranges (multilateration, fukf's β rule), the motion input (IMU, else odometry
/// yaw rate) and the latest GNSS fix, and builds the initial state (configured, first GNSS
/// fix or first multilateration fix). A Song method implements on_imu / on_odometry (motion),
/// on_measurements (one Group per timestamp), estimate_at and started().

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/song_measurements.hpp"
#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/estimators/song_options.hpp"
#include "tagnav/estimators/song_ranging.hpp"

namespace tagnav::estimators::song {

class SongDriver : public EventPipeline {
 public:
  SongDriver(const EstimatorContext& context, const CommonOptions& common);

  /// Measurements sharing one timestamp, ranges converted (RFID first, then radio ranges,
  /// each in arrival order).
  struct Group {
    double t = 0.0;
    std::vector<RangeObservation> ranges;
    std::optional<double> wheel_speed_mps;
    std::optional<double> compass_yaw_rad;
    std::optional<io::GnssRecord> gnss;
    [[nodiscard]] std::size_t events() const {
      return ranges.size() + (wheel_speed_mps ? 1 : 0) + (compass_yaw_rad ? 1 : 0) + (gnss ? 1 : 0);
    }
  };

 protected:
  /// For the methods that use RSSI ranges: throws tagnav::Error when RSSI cannot become a
  /// range (RangeConverter::require_rssi_conversion).
  void require_range_conversion(bool only_for_start = false) const {
    converter_.require_rssi_conversion(only_for_start);
  }
  /// One group of measurements at group.t; account for every event.
  virtual void on_measurements(const Group& group) = 0;
  /// Whether the method has started (its filter exists / it made a fix).
  [[nodiscard]] virtual bool started() const = 0;
  /// nullptr: ranges are converted and passed on; else the reason they are ignored now
  /// (dr after its start: "ranges not used by dr"), without conversion.
  [[nodiscard]] virtual const char* ranges_ignored() const { return nullptr; }

  [[nodiscard]] const CommonOptions& common() const noexcept { return common_; }
  /// The IMU sample / odometry that drive input_at() from now on (zero-order hold).
  void hold_input(const io::ImuRecord& imu) { imu_ = imu; }
  void hold_input(const io::OdometryRecord& odometry) { odometry_ = odometry; }
  /// Ranges received in (t − window, t], newest per (tag, antenna), for auto-init and
  /// multilateration.
  [[nodiscard]] std::vector<RangeObservation> recent_ranges(double t, double window_s) const;
  /// Builds the initial 5-state and covariance at time t from the options or, without a
  /// configured position, from the latest GNSS fix or a multilateration fix on the recent
  /// ranges (InitialState::start). nullopt: not yet.
  [[nodiscard]] std::optional<std::pair<State, StateMatrix>> initial_state(double t) const;
  /// The motion input valid at time t: the IMU [ax, ay, ωz]; else (no IMU within
  /// imu_timeout_s) the odometry's [0, v ωz, ωz] (no slip: the centripetal force of speed v
  /// at yaw rate ωz, no longitudinal acceleration); else zero (constant velocity).
  [[nodiscard]] MotionInput input_at(double t) const;
  /// The latest GNSS fix at or before the group being processed.
  [[nodiscard]] const std::optional<io::GnssRecord>& latest_gnss() const noexcept { return gnss_; }
  /// "<name> never started: ..." from what the run lacked (RunSummary::not_started_reason).
  [[nodiscard]] std::string not_started_reason() const override;

 private:
  void on_group(const EventGroup& group) final;
  void remember(double t, int antenna, const RangeObservation& range);

  CommonOptions common_;
  RangeConverter converter_;
  std::optional<io::ImuRecord> imu_;
  std::optional<io::OdometryRecord> odometry_;
  std::optional<io::GnssRecord> gnss_;
  struct RecentRange {
    double t;
    int antenna;
    RangeObservation range;
  };
  std::vector<RecentRange> recent_;
  std::size_t ranges_seen_ = 0;
};

/// Copies position/velocity/yaw/covariance of a 5-state into an Estimate.
[[nodiscard]] Estimate make_estimate(double t, const State& x, const StateMatrix& P,
                                     double vehicle_height_m, int signals_used);

}  // namespace tagnav::estimators::song
