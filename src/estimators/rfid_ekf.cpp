#include "tagnav/estimators/rfid_ekf.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators {

void RfidEkfOptions::validate() const {
  common.validate();
  if (!(q_position_m2ps > 0.0) || !std::isfinite(q_position_m2ps)) {
    throw Error("", 0, "q_position_m2ps", "expected a random-walk density > 0 [m^2/s]");
  }
}

RfidEkfOptions RfidEkfOptions::from_yaml(const YAML::Node& node) {
  RfidEkfOptions options;
  song::OptionReader reader(node, "");
  reader.read_common(options.common);
  reader.read("q_position_m2ps", options.q_position_m2ps);
  reader.read("joseph_form", options.joseph_form);
  reader.finish();
  options.validate();
  return options;
}

RfidEkfEstimator::RfidEkfEstimator(const EstimatorContext& context, const RfidEkfOptions& options)
    : SongDriver(context, options.common), options_(options) {
  options_.validate();
  require_range_conversion();
}

bool RfidEkfEstimator::on_imu(const io::ImuRecord&) {
  ignore("not used by rfid-ekf");  // S §4.2: RFID only
  return false;
}

void RfidEkfEstimator::apply(const song::PositionRangeMeasurement& measurement) {
  const std::size_t events = measurement.ranges.size();
  if (account_update(song::update_with_measured(*ekf_, measurement), events)) {
    signals_since_output_ += static_cast<int>(events);
  }
}

void RfidEkfEstimator::on_group(const Group& group) {
  // Compass readings only rotate the lever arm of an off-centre antenna (S: reader at the
  // centre, then unused); wheel readings are not part of this method.
  if (group.wheel_speed_mps) ignore("not used by rfid-ekf");
  if (group.compass_yaw_rad) accept();
  if (group.ranges.empty()) return;
  if (!ekf_) {
    const auto init = initial_state(group.t);
    if (!init) {
      ignore("before initialisation", group.ranges.size());
      return;
    }
    filter::EkfOptions ekf_options;
    ekf_options.gate_probability = options_.common.gate_probability;
    ekf_options.joseph_form = options_.joseph_form;
    ekf_.emplace(RandomWalkModel{options_.q_position_m2ps}, init->first.head<2>(),
                 init->second.topLeftCorner<2, 2>(), ekf_options);
    t_filter_ = group.t;
    if (!options_.common.initial.position) {
      accept(group.ranges.size());  // these ranges made the initial fix; not reused
      return;
    }
  }
  ekf_->predict({}, group.t - t_filter_);  // S eq. (11)–(12)
  t_filter_ = group.t;
  song::PositionRangeMeasurement measurement;
  measurement.geometry = options_.common.geometry;
  measurement.yaw_rad = latest_compass().value_or(0.0);
  if (!options_.common.sequential_updates) {
    measurement.ranges = group.ranges;  // S eq. (13)–(15), stacked
    apply(measurement);
    return;
  }
  for (const auto& range : group.ranges) {
    measurement.ranges = {range};
    apply(measurement);
  }
}

std::optional<Estimate> RfidEkfEstimator::estimate_at(double t) {
  if (!ekf_) return std::nullopt;
  filter::Ekf<RandomWalkModel> ahead = *ekf_;
  ahead.predict({}, t - t_filter_);
  Estimate estimate;
  estimate.t = t;
  estimate.position = Eigen::Vector3d(ahead.state()(0), ahead.state()(1),
                                      options_.common.geometry.vehicle_height_m);
  estimate.has_covariance = true;
  estimate.covariance = ahead.covariance();
  estimate.signals_used = signals_since_output_;
  signals_since_output_ = 0;
  return estimate;
}

std::unique_ptr<Estimator> make_rfid_ekf_estimator(const EstimatorContext& context,
                                                   const YAML::Node& config) {
  return std::make_unique<RfidEkfEstimator>(context, RfidEkfOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
