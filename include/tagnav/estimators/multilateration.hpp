#pragma once
/// \file
/// `multilateration` (S §6.3.1, eq. 38 with its squares corrected): at each output epoch,
/// the newest range per tag received within the last `window_s` seconds; with >= 3 distinct
/// non-collinear tags a linear least-squares start, then Gauss–Newton; otherwise no fix.
/// 1 Hz output. Ranging-radio ranges (ranges.csv) are ranges like the RSSI ones.
/// docs/methods/multilateration.md.

#include <memory>
#include <optional>
#include <string>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/estimators/song_common.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// Options of `multilateration` (YAML keys = member names).
struct MultilaterationEstimatorOptions {
  song::CommonOptions common = [] {
    song::CommonOptions c;
    c.output_rate_hz = 1.0;  // S: RFID at 1 Hz
    return c;
  }();
  double window_s = 1.0;  ///< ranges older than this at an epoch are not used [s]
  song::MultilaterationOptions
      solver;  ///< YAML keys max_iterations, tolerance_m, reject_wild_fixes
  void validate() const;
  [[nodiscard]] static MultilaterationEstimatorOptions from_yaml(const YAML::Node& node);
};

class MultilaterationEstimator : public song::SongDriver {
 public:
  MultilaterationEstimator(const EstimatorContext& context,
                           const MultilaterationEstimatorOptions& options);
  [[nodiscard]] std::string name() const override { return "multilateration"; }

 protected:
  void on_imu(const io::ImuRecord& imu) override;
  void on_odometry(const io::OdometryRecord& odometry) override;
  void on_measurements(const Group& group) override;
  std::optional<Estimate> estimate_at(double t) override;
  [[nodiscard]] bool started() const override { return fixed_; }
  [[nodiscard]] std::string not_started_reason() const override;

 private:
  MultilaterationEstimatorOptions options_;
  bool fixed_ = false;  ///< a fix was made at some epoch
};

[[nodiscard]] std::unique_ptr<Estimator> make_multilateration_estimator(
    const EstimatorContext& context, const YAML::Node& config);

}  // namespace tagnav::estimators
