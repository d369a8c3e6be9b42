#include "tagnav/estimators/multilateration.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators {

void MultilaterationEstimatorOptions::validate() const {
  common.validate();
  solver.validate();
  if (!(window_s > 0.0) || !std::isfinite(window_s)) {
    throw Error("", 0, "window_s", "expected a window > 0 [s]");
  }
}

MultilaterationEstimatorOptions MultilaterationEstimatorOptions::from_yaml(const YAML::Node& node) {
  MultilaterationEstimatorOptions options;
  song::OptionReader reader(node, "");
  reader.read_common(options.common);
  reader.read("window_s", options.window_s);
  reader.read("max_iterations", options.solver.max_iterations);
  reader.read("tolerance_m", options.solver.tolerance_m);
  reader.read("reject_wild_fixes", options.solver.reject_wild_fixes);
  reader.finish();
  options.validate();
  return options;
}

MultilaterationEstimator::MultilaterationEstimator(const EstimatorContext& context,
                                                   const MultilaterationEstimatorOptions& options)
    : SongDriver(context, options.common), options_(options) {
  options_.validate();
  require_range_conversion();
}

void MultilaterationEstimator::on_imu(const io::ImuRecord&) {
  ignore(reasons::kNotUsedByMultilateration);  // S eq. (38): ranges only
}

void MultilaterationEstimator::on_odometry(const io::OdometryRecord&) {
  ignore(reasons::kNotUsedByMultilateration);
}

void MultilaterationEstimator::on_measurements(const Group& group) {
  accept(group.ranges.size());  // kept in the recent-range window (SongDriver)
  if (group.wheel_speed_mps) ignore(reasons::kNotUsedByMultilateration);
  if (group.compass_yaw_rad) accept();  // rotates off-centre lever arms
  if (group.gnss) ignore(reasons::kNotUsedByMultilateration);
}

std::string MultilaterationEstimator::not_started_reason() const {
  if (fixed_) return {};
  return "multilateration never made a fix: no epoch had ranges to >= 3 non-collinear tags "
         "within window_s";
}

std::optional<Estimate> MultilaterationEstimator::estimate_at(double t) {
  const std::vector<song::RangeObservation> ranges = recent_ranges(t, options_.window_s);
  std::vector<io::TagId> tags;
  for (const auto& range : ranges) tags.push_back(range.tag_id);
  std::sort(tags.begin(), tags.end());
  if (std::unique(tags.begin(), tags.end()) - tags.begin() < 3) return std::nullopt;  // S: i >= 3
  const song::MultilaterationResult fix = song::multilaterate(
      ranges, options_.common.geometry, latest_compass().value_or(0.0), options_.solver);
  if (!fix.ok) return std::nullopt;
  fixed_ = true;
  Estimate estimate;
  estimate.t = t;
  estimate.position = Eigen::Vector3d(fix.position.x(), fix.position.y(),
                                      options_.common.geometry.vehicle_height_m);
  estimate.has_covariance = true;
  estimate.covariance = fix.covariance;
  estimate.signals_used = static_cast<int>(ranges.size());
  return estimate;
}

std::unique_ptr<Estimator> make_multilateration_estimator(const EstimatorContext& context,
                                                          const YAML::Node& config) {
  return std::make_unique<MultilaterationEstimator>(
      context, MultilaterationEstimatorOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
