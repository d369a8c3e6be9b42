#pragma once
/// \file
/// `fusion-ekf` (S §4.3, eq. 16–17): an EKF on the state [pe, pn, ve, vn, ψ] driven by the
/// IMU inputs [ax, ay, ωz] through the motion model of S eq. (16) (last row ψ + ωz T), with
/// RFID ranges, wheel speed ve cos ψ + vn sin ψ and compass ψ as measurements; 10 Hz output.
/// docs/methods/fusion-ekf.md. The same machinery with ranges switched off is `dr` (dr.hpp).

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

/// Options of `fusion-ekf` (YAML keys = member names; nested maps ranging:, geometry:,
/// initial:, process_noise:). Units in the names.
struct FusionEkfOptions {
  song::CommonOptions common = [] {
    song::CommonOptions c;
    c.output_rate_hz = 10.0;  // S Table 3: 10 Hz
    return c;
  }();
  song::MotionNoise process_noise;
  double wheel_sigma_mps = 0.1;      ///< wheel speed 1σ [m/s]
  double compass_sigma_rad = 0.035;  ///< compass 1σ [rad] (2°)
  /// Not in S: σ [m/s] of the non-holonomic pseudo-measurement (velocity perpendicular to ψ
  /// = 0) applied with every wheel update; 0 = off, S's model (docs/methods/fusion-ekf.md).
  double nonholonomic_sigma_mps = 0.0;
  bool use_ranges = true;  ///< false: ranges only initialise (the `dr` method)
  bool use_wheel = true;
  bool use_compass = true;
  bool joseph_form = true;  ///< Joseph-form covariance update (else P − K S K^T)
  /// Throws tagnav::Error naming the field.
  void validate() const;
  /// Reads a YAML map (null = defaults); unknown keys throw tagnav::Error naming the key.
  [[nodiscard]] static FusionEkfOptions from_yaml(const YAML::Node& node);
};

/// The Fusion-EKF streaming estimator.
class FusionEkfEstimator : public song::SongDriver {
 public:
  FusionEkfEstimator(const EstimatorContext& context, const FusionEkfOptions& options,
                     std::string name = "fusion-ekf");
  [[nodiscard]] std::string name() const override { return name_; }
  /// The filter, once initialised (for tests and diagnostics).
  [[nodiscard]] const filter::Ekf<song::MotionModel>* filter() const {
    return ekf_ ? &*ekf_ : nullptr;
  }

 protected:
  bool on_imu(const io::ImuRecord& imu) override;
  void on_group(const Group& group) override;
  std::optional<Estimate> estimate_at(double t) override;

 private:
  bool initialise(double t);
  void predict_to(double t);
  void apply(const song::FusionMeasurement& measurement, std::size_t events);

  FusionEkfOptions options_;
  std::string name_;
  std::optional<filter::Ekf<song::MotionModel>> ekf_;
  double t_filter_ = 0.0;
  int signals_since_output_ = 0;
};

/// Registry factory.
[[nodiscard]] std::unique_ptr<Estimator> make_fusion_ekf_estimator(const EstimatorContext& context,
                                                                   const YAML::Node& config);

}  // namespace tagnav::estimators
