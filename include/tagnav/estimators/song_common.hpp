#pragma once
/// \file
/// Pieces shared by the Song et al. methods (S §4–§6; docs/methods/{multilateration,rfid-ekf,
/// fusion-ekf,fukf,dr}.md): the 5-state vehicle motion model of S eq. (16)
/// (song_motion_model.hpp) and the range / wheel / compass measurement models of S eq. (14),
/// (17), (19)–(20) (song_measurements.hpp), both inline; RSSI -> range conversion, multilateration
/// (S eq. 38), YAML option reading, and the streaming driver (time checks, grouping of measurements
/// sharing a timestamp, output epochs, accounting) each method builds on.

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/estimators/song_measurements.hpp"
#include "tagnav/estimators/song_motion_model.hpp"
#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/io/records.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators::song {

/// Multilateration (S eq. 38, squares corrected: r_i² = (x − x_i)² + (y − y_i)²).
struct MultilaterationOptions {
  int max_iterations = 10;    ///< Gauss–Newton iterations after the linear start (0: linear only)
  double tolerance_m = 1e-6;  ///< stop when the step is below this [m]
  /// true: no fix when the solution lies farther from every tag than its longest range
  /// + 3σ (it cannot explain the ranges). Not in S: S's plain eq. (38) (max_iterations 0,
  /// this false) keeps such wild fixes.
  bool reject_wild_fixes = true;
  void validate() const;
};
struct MultilaterationResult {
  bool ok = false;  ///< false: < 3 ranges, degenerate geometry or no convergence
  Eigen::Vector2d position = Eigen::Vector2d::Zero();    ///< vehicle centre [m]
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< (J^T W J)^-1 [m²]
  int iterations = 0;
  double rms_residual_m = 0.0;
};
/// Linear least squares (differences of the squared-range equations against their mean)
/// for a start, then weighted Gauss–Newton on the ranges. Needs >= 3 ranges from distinct
/// non-collinear tags. `yaw_rad` rotates the lever arms.
[[nodiscard]] MultilaterationResult multilaterate(const std::vector<RangeObservation>& ranges,
                                                  const RangeGeometry& geometry, double yaw_rad,
                                                  const MultilaterationOptions& options);

/// RSSI -> range conversion settings. The context's ranging model is used when present;
/// otherwise the log-distance law d = 10^((r1 − rssi)/(10 n)) with the tag's own r1 when
/// tags.csv gives one, else `r1` below.
struct RangingOptions {
  /// RSSI at 1 m in the dataset's RSSI unit; unset = −70 dBm (T Table V) on dBm datasets.
  /// Other units (S's normalised 0–255) have no such default: a ranging model, this value,
  /// or a per-tag r1 in tags.csv is required, else construction fails with an Error.
  std::optional<double> r1;
  double exponent = 2.0;          ///< path-loss exponent n > 0
  bool sigma_from_model = false;  ///< true: R from the ranging model's sigma_distance()
  double range_sigma_m = 1.0;     ///< constant range 1σ (S uses one constant R) [m]
  double min_range_m = 0.05;      ///< ranges below are rejected ("range out of limits") [m]
  double max_range_m = 30.0;      ///< ranges above are rejected [m]
  void validate() const;
};

/// Initial state; an absent position means "initialise from the first multilateration fix".
struct InitialState {
  std::optional<Eigen::Vector2d> position;             ///< [m]
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< [m/s]; auto: wheel speed along ψ
  std::optional<double> yaw;  ///< [rad]; auto: latest compass reading, else 0
  double sigma_position_m = 3.0;
  double sigma_velocity_mps = 2.0;
  double sigma_yaw_rad = 0.3;  ///< used when the yaw is given or comes from the compass
  double init_window_s = 1.0;  ///< auto-init: ranges received within this window
  void validate() const;
};

/// Options every Song method shares.
struct CommonOptions {
  double output_rate_hz = 10.0;     ///< estimate epochs per second (> 0)
  bool sequential_updates = false;  ///< false: one stacked update per timestamp (S eq. 17, 19)
  double gate_probability = 0.0;    ///< χ² gate probability in [0, 1); 0 = off (S has none)
  double imu_timeout_s = 0.2;       ///< older IMU input is replaced by zero (constant velocity)
  RangingOptions ranging;
  RangeGeometry geometry;
  InitialState initial;
  void validate() const;
};

/// Reads a YAML map of options, remembering which keys were read so that unknown keys can
/// be reported (tagnav::Error naming the key and the YAML line).
/// Checks the in-vehicle sensor noise of the 5-state filters (wheel σ > 0 [m/s], compass
/// σ > 0 [rad], non-holonomic σ >= 0 [m/s], 0 = off); throws tagnav::Error naming the key.
void validate_sensor_noise(double wheel_sigma_mps, double compass_sigma_rad,
                           double nonholonomic_sigma_mps);

class OptionReader {
 public:
  OptionReader(const YAML::Node& node, std::string prefix);
  ~OptionReader();
  OptionReader(const OptionReader&) = delete;
  OptionReader& operator=(const OptionReader&) = delete;

  void read(const char* key, double& value);
  void read(const char* key, bool& value);
  void read(const char* key, int& value);
  void read(const char* key, std::optional<double>& value);
  void read(const char* key, std::optional<Eigen::Vector2d>& value);
  void read(const char* key, Eigen::Vector2d& value);
  /// Nested map `key:` (may be absent).
  [[nodiscard]] OptionReader child(const char* key);
  /// Throws for any key that was not read.
  void finish() const;

  /// Reads the CommonOptions keys (output_rate_hz, sequential_updates, gate_probability,
  /// imu_timeout_s, ranging:, geometry:, initial:).
  void read_common(CommonOptions& common);
  void read_motion_noise(MotionNoise& noise);
  /// Reads the in-vehicle sensor noise keys the 5-state filters share: wheel_sigma_mps,
  /// compass_sigma_rad, nonholonomic_sigma_mps.
  void read_sensor_noise(double& wheel_sigma_mps, double& compass_sigma_rad,
                         double& nonholonomic_sigma_mps);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The input checks every streaming method applies before using an event (SPEC §7): a
/// non-finite time, a time before `last_t`, a non-finite value or an absurd wheel speed.
/// Returns the rejection reason (a string literal, the words of RunSummary::rejected) or
/// nullptr when the event may be used.
[[nodiscard]] const char* input_rejection(const io::Event& event,
                                          const std::optional<double>& last_t);

/// The streaming driver every Song method builds on. It checks times and values, converts
/// RFID packets to ranges (tag look-up, lever arm, ranging model), groups the measurements
/// that share a timestamp, schedules output epochs on the grid k / output_rate_hz, and
/// keeps the accounting (SPEC §7). Derived classes implement the hooks.
class SongDriver : public Estimator {
 public:
  SongDriver(const EstimatorContext& context, const CommonOptions& common);
  // Not copyable: the counter cache points into this driver's own summary.
  SongDriver(const SongDriver&) = delete;
  SongDriver& operator=(const SongDriver&) = delete;

  void process(const io::Event& event, std::vector<Estimate>& out) final;
  void finish(std::vector<Estimate>& out) final;
  [[nodiscard]] const RunSummary& summary() const final { return summary_; }

  /// Measurements sharing one timestamp.
  struct Group {
    double t = 0.0;
    std::vector<RangeObservation> ranges;
    std::optional<double> wheel_speed_mps;
    std::optional<double> compass_yaw_rad;
    [[nodiscard]] std::size_t events() const {
      return ranges.size() + (wheel_speed_mps ? 1 : 0) + (compass_yaw_rad ? 1 : 0);
    }
  };

 protected:
  /// For the methods that use ranges: throws tagnav::Error when RSSI cannot become a range
  /// (no ranging model, no r1 option, a dataset not in dBm and tags without their own r1).
  /// `only_for_start`: the method ranges only for its first fix (dr), so the message also
  /// offers a configured initial position.
  void require_range_conversion(bool only_for_start = false) const;
  /// An IMU sample (time-checked, finite). Return true when used.
  virtual bool on_imu(const io::ImuRecord& imu) = 0;
  /// One group of measurements at group.t; account for every event with accept(), ignore()
  /// or reject().
  virtual void on_group(const Group& group) = 0;
  /// The estimate at output time t (>= every processed event time), or nullopt (no fix).
  virtual std::optional<Estimate> estimate_at(double t) = 0;

  void accept(std::size_t events = 1) { summary_.events_used += events; }
  /// Events refused for what they contain (RunSummary::rejected).
  void reject(const std::string& reason, std::size_t events = 1) {
    if (events > 0) summary_.rejected[reason] += events;
  }
  /// As above for a reason with static storage (a string literal): its counter is found by
  /// the pointer after the first use (no std::string built, no map searched per event).
  void reject(const char* reason, std::size_t events = 1) {
    count_cached(summary_.rejected, reason, events);
  }
  /// Valid events this method does not use by design or configuration
  /// (RunSummary::ignored); `reason` a string literal (cached like reject()), so the
  /// per-event calls of a method without a model for a sensor (rfid-ekf: every IMU sample)
  /// stay cheap.
  void ignore(const char* reason, std::size_t events = 1) {
    count_cached(summary_.ignored, reason, events);
  }
  /// Accounts for one filter update of `events` events: used when applied, else rejected
  /// with the filter's status. Returns whether it was applied.
  template <class UpdateResult>
  bool account_update(const UpdateResult& result, std::size_t events) {
    if (result.applied()) {
      accept(events);
      return true;
    }
    reject("filter: " + std::string(filter::to_string(result.status)), events);
    return false;
  }
  [[nodiscard]] const CommonOptions& common() const noexcept { return common_; }
  [[nodiscard]] const EstimatorContext& context() const noexcept { return context_; }
  /// Latest compass reading seen so far (any time <= now), for lever arms and init.
  [[nodiscard]] const std::optional<double>& latest_compass() const noexcept { return compass_; }
  [[nodiscard]] const std::optional<double>& latest_wheel() const noexcept { return wheel_; }
  /// Ranges received in (t − window, t], newest per (tag, antenna), for auto-init and
  /// multilateration.
  [[nodiscard]] std::vector<RangeObservation> recent_ranges(double t, double window_s) const;
  /// Builds the initial 5-state and covariance at time t from the options or, without a
  /// configured position, from a multilateration fix on the recent ranges. nullopt: not yet.
  [[nodiscard]] std::optional<std::pair<State, StateMatrix>> initial_state(double t) const;
  /// The IMU input valid at time t (zero when the last sample is older than imu_timeout_s).
  [[nodiscard]] MotionInput input_at(double t) const;

 private:
  void count_cached(std::map<std::string, std::size_t>& counts, const char* reason,
                    std::size_t events) {
    if (events == 0) return;
    for (const auto& counter : counters_) {
      if (counter.reason == reason && counter.map == &counts) {
        *counter.count += events;
        return;
      }
    }
    std::size_t& count = counts[reason];
    count += events;
    counters_.push_back({reason, &counts, &count});
  }
  void flush_pending();
  void emit_until(double t, bool inclusive, std::vector<Estimate>& out);
  std::optional<RangeObservation> convert(const io::RfidRecord& rfid);

  EstimatorContext context_;
  CommonOptions common_;
  double default_r1_ = 0.0;  ///< r1 for tags without their own (RangingOptions::r1 resolved)
  RunSummary summary_;
  std::optional<Group> pending_;
  std::optional<double> last_t_;
  std::optional<long long> next_epoch_;  ///< index k of the next output time k / rate
  std::optional<double> compass_;
  std::optional<double> wheel_;
  std::optional<io::ImuRecord> imu_;
  struct RecentRange {
    double t;
    int antenna;
    RangeObservation range;
  };
  std::vector<RecentRange> recent_;
  struct Counter {
    const char* reason;
    const std::map<std::string, std::size_t>* map;  ///< summary_.ignored or summary_.rejected
    std::size_t* count;                             ///< into *map (map nodes never move)
  };
  std::vector<Counter> counters_;
};

/// Copies position/velocity/yaw/covariance of a 5-state into an Estimate.
[[nodiscard]] Estimate make_estimate(double t, const State& x, const StateMatrix& P,
                                     double vehicle_height_m, int signals_used);

}  // namespace tagnav::estimators::song
