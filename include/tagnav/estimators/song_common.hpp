#pragma once
/// \file
/// Pieces shared by the Song et al. methods (S §4–§6; docs/methods/{multilateration,rfid-ekf,
/// fusion-ekf,fukf,dr}.md): the 5-state vehicle motion model of S eq. (16), the range /
/// wheel / compass measurement models of S eq. (14), (17), (19)–(20), RSSI -> range
/// conversion, multilateration (S eq. 38), YAML option reading, and the streaming driver
/// (time checks, grouping of measurements sharing a timestamp, output epochs, accounting)
/// each method builds on.

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/filter/concepts.hpp"
#include "tagnav/filter/types.hpp"
#include "tagnav/io/records.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators::song {

/// State order [pe, pn, ve, vn, ψ]: the order of S §4.3's text and §5.3 (eq. 16 prints the
/// rows as [pe, ve, pn, vn, ψ]; the equations are the same, only the order differs).
enum StateIndex : int { kPe = 0, kPn, kVe, kVn, kYaw, kStateDim };

using State = filter::Vector<kStateDim>;
using StateMatrix = filter::Matrix<kStateDim>;

/// IMU input U = [ax, ay, ωz] (S eq. 16): body-frame longitudinal and lateral specific force
/// [m/s²] and yaw rate [rad/s].
using MotionInput = Eigen::Vector3d;

/// Process noise of the motion model.
struct MotionNoise {
  double accel_sigma_mps2 = 0.1;  ///< 1σ of each accelerometer sample (S §6: 0.1 m/s²)
  double gyro_sigma_radps = 0.2 * 3.14159265358979323846 / 180.0;  ///< S §6: 0.2 °/s
  double q_position_m2ps = 0.01;   ///< extra white-noise density on pe, pn [m²/s]
  double q_velocity_m2ps3 = 0.05;  ///< extra density on ve, vn (bias, slope, model error) [m²/s³]
  double q_yaw_rad2ps = 1e-5;      ///< extra density on ψ (gyro bias) [rad²/s]
  void validate() const;
};

/// The improved vehicle motion model, S eq. (16), with the last row corrected to ψ + ωz T
/// (the paper prints ψ + ωz, dropping T). With c = cos ψ, s = sin ψ:
///   a_e = ax c − ay s,  a_n = ax s + ay c,
///   pe' = pe + ve T + a_e T²/2,  pn' = pn + vn T + a_n T²/2,
///   ve' = ve + a_e T,  vn' = vn + a_n T,  ψ' = ψ + ωz T.
/// Q = G diag(σa², σa², σω²) G^T + diag(q_p, q_p, q_v, q_v, q_ψ) T, G = ∂f/∂U (the
/// accelerometer and gyro noise held over the step) plus model-error densities.
struct MotionModel {
  static constexpr int kStateDim = song::kStateDim;
  using State = song::State;
  using Input = MotionInput;
  MotionNoise noise_options;

  static constexpr bool is_angle(int i) { return i == kYaw; }
  [[nodiscard]] State predict(const State& x, const Input& u, double dt) const;
  /// F = ∂f/∂x, analytic.
  [[nodiscard]] StateMatrix jacobian(const State& x, const Input& u, double dt) const;
  /// G = ∂f/∂U (5 × 3), analytic.
  [[nodiscard]] Eigen::Matrix<double, 5, 3> input_jacobian(const State& x, double dt) const;
  /// Q(dt); Q(0) = 0. G Σ G^T does not depend on ψ (the rotation cancels: the two
  /// accelerometer axes have the same σ), so Q is evaluated in closed form without trig.
  [[nodiscard]] StateMatrix noise(const State& x, const Input& u, double dt) const;
  /// The EKF time update in one pass (filter::FusedPropagationModel): returns f(x) and writes
  /// F P F^T (F applied through its sparsity: identity plus six entries) and Q, evaluating
  /// cos ψ, sin ψ once instead of once each in f, F and Q.
  [[nodiscard]] State propagate(const State& x, const Input& u, double dt, const StateMatrix& P,
                                StateMatrix& FPFt, StateMatrix& Q) const;
  /// The UKF time update of all 2n + 1 Merwe points at once (filter::BatchPropagationModel):
  /// for the pairs χ0 ± δ_i the minus point's cos ψ, sin ψ follow from χ0's and the plus
  /// point's by angle addition, so 6 sincos instead of 11. A pair that is not symmetric in ψ
  /// (to 1e-9 rad) is evaluated directly.
  void predict_points(Eigen::Matrix<double, kStateDim, 2 * kStateDim + 1>& points, const Input& u,
                      double dt) const;

 private:
  [[nodiscard]] static State predict_with(const State& x, double c, double s, const Input& u,
                                          double dt);
};

/// One range from an antenna to a tag (converted from RSSI).
struct RangeObservation {
  io::TagId tag_id = 0;
  Eigen::Vector3d p_tag_enu = Eigen::Vector3d::Zero();       ///< [m]
  Eigen::Vector3d p_antenna_body = Eigen::Vector3d::Zero();  ///< lever arm [m]
  double range_m = 0.0;                                      ///< measured range [m]
  double sigma_m = 1.0;                                      ///< 1σ [m]
};

/// Geometry settings of the range model.
struct RangeGeometry {
  double vehicle_height_m = 0.0;  ///< ENU z of the vehicle centre (the state is 2-D)
  bool horizontal = false;        ///< true: S's 2-D distance (ignore heights)
};

/// Predicted range and its gradient with respect to (pe, pn, ψ). The antenna sits at
/// [pe, pn, z_v] + R_z(ψ) p_antenna_body. S eq. (14)/(17) is the special case of a zero
/// lever arm and equal heights.
struct RangePrediction {
  double range_m = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  ///< [∂/∂pe, ∂/∂pn, ∂/∂ψ]
};
[[nodiscard]] RangePrediction predict_range(const RangeObservation& range, double pe, double pn,
                                            double yaw, const RangeGeometry& geometry);

/// Stacked measurement on the 5-state model: ranges (S eq. 17/19), then the wheel speed
/// ve cos ψ + vn sin ψ (S eq. 17/20), then (beyond S, optional) the non-holonomic
/// pseudo-measurement −ve sin ψ + vn cos ψ = 0, then the compass ψ (an angle row).
struct FusionMeasurement {
  std::vector<RangeObservation> ranges;
  RangeGeometry geometry;
  bool has_wheel = false;
  double wheel_speed_mps = 0.0;
  double wheel_sigma_mps = 0.1;
  /// Not in S: a car does not slide sideways, so the velocity component perpendicular to ψ
  /// is measured as 0 with σ `nonholonomic_sigma_mps`. The 5-state model otherwise leaves
  /// that component unobserved (the wheel row sees only the component along ψ).
  bool has_nonholonomic = false;
  double nonholonomic_sigma_mps = 0.2;
  bool has_compass = false;
  double compass_yaw_rad = 0.0;
  double compass_sigma_rad = 0.035;

  [[nodiscard]] Eigen::Index size() const;
  /// Input events behind the rows (size() without the pseudo-measurement row).
  [[nodiscard]] std::size_t events() const {
    return static_cast<std::size_t>(size()) - (has_nonholonomic ? 1 : 0);
  }
  [[nodiscard]] bool is_angle(Eigen::Index row) const;
  [[nodiscard]] Eigen::VectorXd predict(const State& x) const;
  [[nodiscard]] filter::MeasurementJacobian<kStateDim> jacobian(const State& x) const;
  [[nodiscard]] Eigen::MatrixXd noise() const;
  [[nodiscard]] Eigen::VectorXd measured() const;  ///< z in the same row order
  // The same into storage of size() rows (filter::InPlaceDifferentiableMeasurementModel).
  void predict_into(const State& x, Eigen::Ref<Eigen::VectorXd> z) const;
  void jacobian_into(const State& x, Eigen::Ref<filter::MeasurementJacobian<kStateDim>> H) const;
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const;
  void measured_into(Eigen::Ref<Eigen::VectorXd> z) const;
};

/// Ranges on the 2-state [pe, pn] model of RFID-EKF (S eq. 10–15). The lever arm is rotated
/// by a known heading `yaw_rad` (latest compass, or 0 with no compass).
struct PositionRangeMeasurement {
  std::vector<RangeObservation> ranges;
  RangeGeometry geometry;
  double yaw_rad = 0.0;

  [[nodiscard]] Eigen::Index size() const { return static_cast<Eigen::Index>(ranges.size()); }
  [[nodiscard]] bool is_angle(Eigen::Index) const { return false; }
  [[nodiscard]] Eigen::VectorXd predict(const filter::Vector<2>& x) const;
  /// S §4.2's H with the erratum fixed: second column (pn − y_i)/D_i.
  [[nodiscard]] filter::MeasurementJacobian<2> jacobian(const filter::Vector<2>& x) const;
  [[nodiscard]] Eigen::MatrixXd noise() const;
  [[nodiscard]] Eigen::VectorXd measured() const;
  // The same into storage of size() rows (filter::InPlaceDifferentiableMeasurementModel).
  void predict_into(const filter::Vector<2>& x, Eigen::Ref<Eigen::VectorXd> z) const;
  void jacobian_into(const filter::Vector<2>& x,
                     Eigen::Ref<filter::MeasurementJacobian<2>> H) const;
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const;
  void measured_into(Eigen::Ref<Eigen::VectorXd> z) const;
};

/// filter.update(measurement, measurement.measured()) with z on the stack when it has at
/// most filter::kMaxStackRows rows (no heap allocation per update).
template <class Filter, class Measurement>
[[nodiscard]] filter::UpdateResult update_with_measured(Filter& filter,
                                                        const Measurement& measurement) {
  const Eigen::Index rows = measurement.size();
  if (rows > filter::kMaxStackRows) return filter.update(measurement, measurement.measured());
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, filter::kMaxStackRows, 1> z(rows);
  measurement.measured_into(z);
  return filter.update(measurement, z);
}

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
