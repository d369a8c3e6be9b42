#pragma once
/// \file
/// `rfid-ekf` (S §4.2, eq. 10–15): an EKF on [pe, pn] with a random-walk model (A = I,
/// Q = q_position · T · I) and the RFID ranges as measurements; 1 Hz output. Beyond S:
/// ranging-radio ranges (ranges.csv) as ranges, and GNSS fixes (gnss.csv) as χ²-gated
/// position measurements and as a start. docs/methods/rfid-ekf.md.

#include <memory>
#include <optional>
#include <string>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/estimators/song_common.hpp"
#include "tagnav/filter/ekf.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// S eq. (10)–(12): X(k) = X(k−1) + W, W ~ N(0, q T I).
struct RandomWalkModel {
  static constexpr int kStateDim = 2;
  using State = filter::Vector<2>;
  struct Input {};
  double q_position_m2ps = 25.0;

  static constexpr bool is_angle(int) { return false; }
  [[nodiscard]] State predict(const State& x, const Input&, double) const { return x; }
  [[nodiscard]] filter::Matrix<2> jacobian(const State&, const Input&, double) const {
    return filter::Matrix<2>::Identity();  // A_RFID
  }
  [[nodiscard]] filter::Matrix<2> noise(const State&, const Input&, double dt) const {
    return q_position_m2ps * dt * filter::Matrix<2>::Identity();
  }
};

/// Options of `rfid-ekf` (YAML keys = member names).
struct RfidEkfOptions {
  song::CommonOptions common = [] {
    song::CommonOptions c;
    c.output_rate_hz = 1.0;  // S Table 3: 1 Hz
    return c;
  }();
  /// Random-walk density [m²/s]: a car at v m/s moves v m per second, so q ≈ v² keeps the
  /// model honest; 25 m²/s (5 m/√s) suits tunnel speeds of 5–10 m/s.
  double q_position_m2ps = 25.0;
  /// RFID outage [s]: after this long without an applied range update the random walk no
  /// longer describes the car, which drifts away at its speed, not by diffusion. The
  /// covariance then also grows by (v̂ · gap)² (v̂: the speed of the filter's own track over
  /// the last fixes, √q before there is one), so σ stays honest during an outage and the
  /// first fix after it is not gated away. > 0; the default (3 s) is above the gaps between
  /// tag clusters 30 m apart at tunnel speeds, so normal runs are unchanged.
  double outage_after_s = 3.0;
  bool joseph_form = true;
  bool use_gnss = true;  ///< GNSS fixes as position updates (the start may still use them)
  void validate() const;
  [[nodiscard]] static RfidEkfOptions from_yaml(const YAML::Node& node);
};

/// The RFID-EKF streaming estimator.
class RfidEkfEstimator : public song::SongDriver {
 public:
  RfidEkfEstimator(const EstimatorContext& context, const RfidEkfOptions& options);
  [[nodiscard]] std::string name() const override { return "rfid-ekf"; }
  [[nodiscard]] const filter::Ekf<RandomWalkModel>* filter() const {
    return ekf_ ? &*ekf_ : nullptr;
  }

 protected:
  void on_imu(const io::ImuRecord& imu) override;
  void on_odometry(const io::OdometryRecord& odometry) override;
  void on_measurements(const Group& group) override;
  std::optional<Estimate> estimate_at(double t) override;
  [[nodiscard]] bool started() const override { return ekf_.has_value(); }

 private:
  void apply(const song::PositionRangeMeasurement& measurement);
  /// Outage variance [m²] per axis at time t on top of the random walk's (outage_after_s).
  [[nodiscard]] double outage_variance(double t) const;
  /// Records an applied update at time t (the outage clock and the track speed).
  void record_fix(double t);

  RfidEkfOptions options_;
  std::optional<filter::Ekf<RandomWalkModel>> ekf_;
  double t_filter_ = 0.0;
  int signals_since_output_ = 0;
  double last_fix_t_ = 0.0;         // time of the last applied range update [s]
  double inflated_variance_ = 0.0;  // outage variance already added to the filter [m²]
  double speed_ref_t_ = 0.0;        // start of the current track-speed sample [s]
  Eigen::Vector2d speed_ref_position_ = Eigen::Vector2d::Zero();
  double track_speed_mps_ = -1.0;  // smoothed track speed, < 0 = none yet
};

[[nodiscard]] std::unique_ptr<Estimator> make_rfid_ekf_estimator(const EstimatorContext& context,
                                                                 const YAML::Node& config);

}  // namespace tagnav::estimators
