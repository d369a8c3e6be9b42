#pragma once
/// \file
/// The Song methods on the event pipeline (event_pipeline.hpp): converts the resolved RFID
/// readings (RSSI -> range) and ranging-radio distances into song::RangeObservation, keeps
/// the recent ranges (multilateration, fukf's β rule), the motion input (IMU, else odometry
/// yaw rate) and the latest GNSS fix, and builds the initial state (configured, first GNSS
/// fix or first multilateration fix). A Song method implements on_imu / on_odometry (motion),
/// on_measurements (one Group per timestamp), estimate_at and started(). The 5-state filter
/// methods (fusion-ekf, ukf, dr, fukf) derive from FilterDriver below, which holds their one
/// event sequence (sensor switch off -> ignored; not started -> ignored, input held; else
/// predict to the event, update, hold) and leaves them only their model calls.

#include <algorithm>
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
  /// When the input valid at t (input_at(t)) expires: its IMU sample's (else its odometry's)
  /// time + imu_timeout_s; t itself when there is none (the input is already zero).
  [[nodiscard]] double input_expires(double t) const;
  /// Steps `predict(u, dt)` over (t0, t1]: the input valid at t0 until it expires, zero after
  /// (a zero-order hold that does not outlive its sample: without it, one IMU sample before a
  /// long gap in every input drove the filter for the whole gap — fusion-ekf went 15 km off
  /// the map over a 510 s gap, found by the locate fuzz target in session 17).
  template <class Predict>
  void predict_held(double t0, double t1, Predict predict) const {
    if (!(t1 > t0)) return;
    const double until = std::min(input_expires(t0), t1);
    if (until > t0) predict(input_at(t0), until - t0);
    if (t1 > until) predict(MotionInput::Zero(), t1 - until);  // until >= t0: input_expires
  }
  /// The latest GNSS fix at or before the group being processed.
  [[nodiscard]] const std::optional<io::GnssRecord>& latest_gnss() const noexcept { return gnss_; }
  /// "<name> never started: ..." from what the run lacked (RunSummary::not_started_reason).
  [[nodiscard]] std::string not_started_reason() const override;
  /// The χ²-gated update of `filter` (state [pe, pn, ...]) with a GNSS fix (σ from the fix,
  /// else common().gnss_sigma_m); accounts for the fix (rejected kGnssGated when gated).
  /// Returns whether it was applied.
  template <class Filter>
  bool update_gnss(Filter& filter, const io::GnssRecord& fix) {
    GnssPositionMeasurement<Filter::kN> gnss;
    gnss.position_enu = fix.position.head<2>();
    gnss.sigma_m = fix.sigma_h_m > 0.0 ? fix.sigma_h_m : common_.gnss_sigma_m;
    const double p = common_.gnss_gate_probability;
    if (p > 0.0 && gnss.nis(filter.state(), filter.covariance()) > chi_square_2dof_gate(p)) {
      reject(reasons::kGnssGated);
      return false;
    }
    return account_update(update_with_measured(filter, gnss), 1);
  }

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

/// The event sequence of the 5-state filter methods (fusion-ekf, ukf, dr: fusion_ekf.hpp;
/// fukf: fukf.hpp) on SongDriver. An IMU sample or odometry (motion input) predicts the filter
/// to its time and is then held as the input (zero-order hold); odometry's speed is a wheel
/// update. A group's ranges, wheel speed and compass heading pass the sensor switches into
/// one stacked FusionMeasurement (S eq. 17), its GNSS fix beside it. Before the start every
/// event is ignored ("before initialisation"); a configured initial position starts the
/// filter at the first event, an automatic start waits for a group whose GNSS or ranges
/// give initial_state() (those events made the start and are not reused). The method
/// implements the hooks: initialise, predict_to, update_vehicle, update_group (and
/// estimate_at, started).
class FilterDriver : public SongDriver {
 public:
  /// Which in-vehicle sensors update the filter and with what noise.
  struct Sensors {
    SensorSwitches use;
    double wheel_sigma_mps = 0.1;         ///< wheel / odometry speed 1σ [m/s], > 0
    double compass_sigma_rad = 0.035;     ///< compass 1σ [rad], > 0
    double nonholonomic_sigma_mps = 0.0;  ///< with every wheel row; 0 = off (not in S)
    /// dr: ranges and GNSS are not part of the method by design (only the start uses them);
    /// they are counted as "... not used by dr" whatever the switches say.
    bool dead_reckoning = false;
    StandstillHold standstill;  ///< zero-velocity hold (not in S)
  };
  /// The Sensors of a method's options (members sensors, wheel_sigma_mps, compass_sigma_rad,
  /// nonholonomic_sigma_mps: FusionEkfOptions, FukfOptions).
  template <class FilterOptions>
  [[nodiscard]] static Sensors sensors_of(const FilterOptions& options,
                                          bool dead_reckoning = false) {
    return {options.sensors,
            options.wheel_sigma_mps,
            options.compass_sigma_rad,
            options.nonholonomic_sigma_mps,
            dead_reckoning,
            options.standstill};
  }
  /// Throws tagnav::Error when the ranges (updates, or the start) need an RSSI conversion
  /// that the dataset and options do not give.
  FilterDriver(const EstimatorContext& context, const CommonOptions& common,
               const Sensors& sensors);

 protected:
  /// Starts the filter at t from initial_state(t); false: not possible yet.
  virtual bool initialise(double t) = 0;
  /// Predicts the filter from its time to t (no-op for t at or before it) with input_at().
  virtual void predict_to(double t) = 0;
  /// An odometry speed at the filter's time: the wheel row (+ the non-holonomic row when on).
  virtual void update_vehicle(const FusionMeasurement& wheel) = 0;
  /// The rows of one timestamp after the switches (ranges, wheel, compass; may be empty) and
  /// its GNSS fix when used (else nullptr), at the filter's time. The method applies them
  /// (stacked or, with common().sequential_updates, one at a time: for_each_row) and
  /// accounts for them (account_update, update_gnss).
  virtual void update_group(const FusionMeasurement& rows, const io::GnssRecord* gnss) = 0;
  /// While stopped (Sensors::standstill), after every event: the rows "velocity = 0" along
  /// and across ψ, at the filter's time. A pseudo-measurement: no event to account for.
  virtual void update_zero_velocity(const FusionMeasurement& zero_velocity) = 0;
  /// The filter's state now (its speed decides whether a still IMU may be a stop).
  [[nodiscard]] virtual State state_now() const = 0;
  /// The covariance of state_now() (the speed's uncertainty: a still IMU is a stop only
  /// while the filter knows it is slow).
  [[nodiscard]] virtual StateMatrix covariance_now() const = 0;
  /// While stopped with Sensors::standstill.keep_position_covariance: raises the position
  /// covariance (on the scale of covariance_now()) to at least `floor` [m²]
  /// (position_covariance_at_least), the state unchanged.
  virtual void keep_position_covariance(const Eigen::Matrix2d& floor) = 0;

  void on_imu(const io::ImuRecord& imu) final;
  void on_odometry(const io::OdometryRecord& odometry) final;
  void on_measurements(const Group& group) final;
  [[nodiscard]] const char* ranges_ignored() const final;
  [[nodiscard]] const Sensors& sensors() const noexcept { return sensors_; }
  /// Whether the zero-velocity hold is on now (for tests and diagnostics).
  [[nodiscard]] bool stopped() const noexcept { return stopped_; }

  /// The sequential option: rows.ranges one at a time, then the wheel row (with its
  /// non-holonomic row), then the compass row, each as its own measurement passed to
  /// apply(measurement, is_vehicle) (is_vehicle: a wheel / compass row, not a range).
  template <class Apply>
  static void for_each_row(const FusionMeasurement& rows, Apply&& apply) {
    for (const auto& range : rows.ranges) {
      FusionMeasurement single;
      single.geometry = rows.geometry;
      single.ranges = {range};
      apply(static_cast<const FusionMeasurement&>(single), false);
    }
    FusionMeasurement vehicle = vehicle_rows(rows);
    if (vehicle.has_wheel) {
      FusionMeasurement wheel = vehicle;
      wheel.has_compass = false;
      apply(static_cast<const FusionMeasurement&>(wheel), true);
    }
    if (vehicle.has_compass) {
      vehicle.has_wheel = false;
      vehicle.has_nonholonomic = false;
      apply(static_cast<const FusionMeasurement&>(vehicle), true);
    }
  }
  /// rows without its ranges: the wheel / non-holonomic / compass rows.
  [[nodiscard]] static FusionMeasurement vehicle_rows(const FusionMeasurement& rows);

 private:
  /// Initialises at t from a configured position when not yet started; false: not started.
  bool started_at(double t);
  [[nodiscard]] FusionMeasurement wheel_row(double speed_mps) const;
  /// Feeds a wheel speed to the detector (when the wheel is used).
  void watch_wheel(double t, double speed_mps);
  /// After an event at t: re-evaluates the stop (every kStandstillCheckS) and, while
  /// stopped, applies the zero-velocity rows.
  void hold_if_stopped(double t);

  Sensors sensors_;
  std::optional<togashi::StandstillDetector> standstill_;
  bool stopped_ = false;
  double next_check_t_ = -1e300;
  /// The position covariance when the current stop began (keep_position_covariance).
  Eigen::Matrix2d stop_position_covariance_ = Eigen::Matrix2d::Zero();
};

/// P with its position block raised to at least `floor` [m²]: P + E, where E is `floor` -
/// P_pos with its negative eigenvalues set to 0 in the position block and zero elsewhere
/// (adding a PSD matrix keeps P PSD; P_pos' - floor is PSD afterwards); nullopt when P_pos
/// is already at least `floor` (nothing to add). Standstill hold.
[[nodiscard]] std::optional<StateMatrix> position_covariance_at_least(const StateMatrix& P,
                                                                      const Eigen::Matrix2d& floor);

/// Copies position/velocity/yaw/covariance of a 5-state into an Estimate.
[[nodiscard]] Estimate make_estimate(double t, const State& x, const StateMatrix& P,
                                     double vehicle_height_m, int signals_used);

}  // namespace tagnav::estimators::song
