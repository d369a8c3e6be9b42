#pragma once
/// \file
/// `fusion-ekf` (S §4.3, eq. 16–17): an EKF on the state [pe, pn, ve, vn, ψ] driven by the
/// IMU inputs [ax, ay, ωz] through the motion model of S eq. (16) (last row ψ + ωz T), with
/// RFID ranges, wheel speed ve cos ψ + vn sin ψ and compass ψ as measurements; 10 Hz output.
/// Beyond S: ranging-radio ranges (ranges.csv), GNSS position fixes (gnss.csv, χ²-gated),
/// odometry (speed + yaw rate, odometry.csv) in place of an IMU, starts from a time or the
/// first GNSS fix, and sensor switches. docs/methods/fusion-ekf.md. The same machinery with
/// ranges switched off is `dr` (dr.hpp), and with a UKF in place of the EKF it is `ukf`
/// (docs/methods/ukf.md): one centralised UKF over every sensor with the stacked update of
/// S eq. (17) — the non-federated reference that fukf's federation (S §5) can be compared
/// with.

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/estimators/song_common.hpp"
#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/sigma_points.hpp"
#include "tagnav/filter/ukf.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// Options of `fusion-ekf` (YAML keys = member names; nested maps ranging:, geometry:,
/// initial:, process_noise:; the switches of `sensors` are top-level keys use_ranges,
/// use_wheel, use_compass, use_imu, use_gnss). Units in the names.
struct FusionEkfOptions {
  song::CommonOptions common = [] {
    song::CommonOptions c;
    c.output_rate_hz = 10.0;  // S Table 3: 10 Hz
    return c;
  }();
  song::MotionNoise process_noise;
  double wheel_sigma_mps = 0.1;      ///< wheel / odometry speed 1σ [m/s]
  double compass_sigma_rad = 0.035;  ///< compass 1σ [rad] (2°)
  /// Not in S: σ [m/s] of the non-holonomic pseudo-measurement (velocity perpendicular to ψ
  /// = 0) applied with every wheel update; 0 = off, S's model (docs/methods/fusion-ekf.md).
  double nonholonomic_sigma_mps = 0.0;
  /// Which sensors update the filter (dr: use_ranges false, ranges only for its start).
  song::SensorSwitches sensors;
  /// Not in S: hold the position while the car stands (`standstill:`; song_options.hpp).
  song::StandstillHold standstill;
  bool joseph_form = true;  ///< EKF only: Joseph-form covariance update (else P − K S K^T)
  /// UKF only (`ukf` method, YAML map `ukf:` with alpha, beta, kappa): the Merwe scaled
  /// sigma points, α = 1, β = 2, κ = 0 by default (sigma_points.hpp), as in fukf.
  filter::MerweParameters sigma_points;
  /// Throws tagnav::Error naming the field.
  void validate() const;
  /// Reads a YAML map (null = defaults); unknown keys throw tagnav::Error naming the key.
  /// The EKF's keys: every key above but `ukf:`.
  [[nodiscard]] static FusionEkfOptions from_yaml(const YAML::Node& node);
  /// The `ukf` method's keys: every key above but `joseph_form`.
  [[nodiscard]] static FusionEkfOptions ukf_from_yaml(const YAML::Node& node);

 private:
  [[nodiscard]] static FusionEkfOptions read(const YAML::Node& node, bool ukf);
};

/// The centralised 5-state fusion filter behind `fusion-ekf`, `dr` and `ukf`: one filter of
/// type `Filter` (filter::Ekf or filter::Ukf over song::MotionModel) predicted with every IMU
/// (or odometry) sample and updated once per timestamp with the stacked measurement of
/// S eq. (17), GNSS fixes as a separate gated update. Defined for those two filters only
/// (explicit instantiations in fusion_ekf.cpp).
template <class Filter>
class FusionFilterEstimator : public song::FilterDriver {
 public:
  FusionFilterEstimator(const EstimatorContext& context, const FusionEkfOptions& options,
                        std::string name);
  [[nodiscard]] std::string name() const override { return name_; }
  /// The filter, once initialised (for tests and diagnostics).
  [[nodiscard]] const Filter* filter() const { return filter_ ? &*filter_ : nullptr; }

 protected:
  std::optional<Estimate> estimate_at(double t) override;
  [[nodiscard]] bool started() const override { return filter_.has_value(); }
  bool initialise(double t) override;
  void predict_to(double t) override;
  void update_vehicle(const song::FusionMeasurement& wheel) override;
  void update_group(const song::FusionMeasurement& rows, const io::GnssRecord* gnss) override;
  void update_zero_velocity(const song::FusionMeasurement& zero_velocity) override;
  [[nodiscard]] song::State state_now() const override { return filter_->state(); }
  [[nodiscard]] song::StateMatrix covariance_now() const override { return filter_->covariance(); }
  void keep_position_covariance(const Eigen::Matrix2d& floor) override {
    const auto raised = song::position_covariance_at_least(filter_->covariance(), floor);
    if (raised) filter_->reset(filter_->state(), *raised);
  }

 private:
  void apply(const song::FusionMeasurement& measurement, std::size_t events);

  FusionEkfOptions options_;
  std::string name_;
  std::optional<Filter> filter_;
  double t_filter_ = 0.0;
  int signals_since_output_ = 0;
};

/// The Fusion-EKF streaming estimator (also `dr`, named so).
class FusionEkfEstimator : public FusionFilterEstimator<filter::Ekf<song::MotionModel>> {
 public:
  FusionEkfEstimator(const EstimatorContext& context, const FusionEkfOptions& options,
                     std::string name = "fusion-ekf")
      : FusionFilterEstimator(context, options, std::move(name)) {}
};

/// The `ukf` streaming estimator: fusion-ekf's model, inputs and stacked update, with the
/// UKF of S §5.3 (eq. 21–33) as the one filter.
class FusionUkfEstimator : public FusionFilterEstimator<filter::Ukf<song::MotionModel>> {
 public:
  FusionUkfEstimator(const EstimatorContext& context, const FusionEkfOptions& options)
      : FusionFilterEstimator(context, options, "ukf") {}
};

/// Registry factories.
[[nodiscard]] std::unique_ptr<Estimator> make_fusion_ekf_estimator(const EstimatorContext& context,
                                                                   const YAML::Node& config);
[[nodiscard]] std::unique_ptr<Estimator> make_fusion_ukf_estimator(const EstimatorContext& context,
                                                                   const YAML::Node& config);

}  // namespace tagnav::estimators
