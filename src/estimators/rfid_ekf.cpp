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
  if (!(outage_after_s > 0.0) || !std::isfinite(outage_after_s)) {
    throw Error("", 0, "outage_after_s", "expected a time > 0 [s]");
  }
}

RfidEkfOptions RfidEkfOptions::from_yaml(const YAML::Node& node) {
  RfidEkfOptions options;
  song::OptionReader reader(node, "");
  reader.read_common(options.common);
  reader.read("q_position_m2ps", options.q_position_m2ps);
  reader.read("outage_after_s", options.outage_after_s);
  reader.read("joseph_form", options.joseph_form);
  reader.read("use_gnss", options.use_gnss);
  reader.finish();
  options.validate();
  return options;
}

RfidEkfEstimator::RfidEkfEstimator(const EstimatorContext& context, const RfidEkfOptions& options)
    : SongDriver(context, options.common), options_(options) {
  options_.validate();
  require_range_conversion();
}

void RfidEkfEstimator::on_imu(const io::ImuRecord&) {
  ignore(reasons::kNotUsedByRfidEkf);  // S §4.2: RFID only
}

void RfidEkfEstimator::on_odometry(const io::OdometryRecord&) {
  ignore(reasons::kNotUsedByRfidEkf);
}

void RfidEkfEstimator::apply(const song::PositionRangeMeasurement& measurement) {
  const std::size_t events = measurement.ranges.size();
  if (account_update(song::update_with_measured(*ekf_, measurement), events)) {
    signals_since_output_ += static_cast<int>(events);
    record_fix(t_filter_);
  }
}

double RfidEkfEstimator::outage_variance(double t) const {
  const double gap = t - last_fix_t_;
  if (!(gap > options_.outage_after_s)) return 0.0;
  // A car moving at v leaves the random walk's √(q·gap) behind: it is v·gap away.
  const double speed =
      track_speed_mps_ >= 0.0 ? track_speed_mps_ : std::sqrt(options_.q_position_m2ps);
  return speed * speed * gap * gap;
}

void RfidEkfEstimator::record_fix(double t) {
  // Track speed from the filtered positions over >= 2 s (shorter spans are noise-dominated),
  // smoothed over a few samples.
  constexpr double kMinSpan_s = 2.0;
  constexpr double kSmoothing = 0.3;
  const Eigen::Vector2d position = ekf_->state();
  const double span = t - speed_ref_t_;
  if (span >= kMinSpan_s) {
    const double sample = (position - speed_ref_position_).norm() / span;
    track_speed_mps_ = track_speed_mps_ < 0.0
                           ? sample
                           : (1.0 - kSmoothing) * track_speed_mps_ + kSmoothing * sample;
    speed_ref_t_ = t;
    speed_ref_position_ = position;
  }
  last_fix_t_ = t;
  inflated_variance_ = 0.0;
}

void RfidEkfEstimator::on_measurements(const Group& group) {
  // Compass readings only rotate the lever arm of an off-centre antenna (S: reader at the
  // centre, then unused); wheel readings are not part of this method.
  if (group.wheel_speed_mps) ignore(reasons::kNotUsedByRfidEkf);
  if (group.compass_yaw_rad) accept();
  const bool gnss = group.gnss.has_value();
  if (group.ranges.empty() && !gnss) return;
  if (!ekf_) {
    const auto init = initial_state(group.t);
    if (!init) {
      ignore(reasons::kBeforeInitialisation, group.ranges.size() + (gnss ? 1 : 0));
      return;
    }
    filter::EkfOptions ekf_options;
    ekf_options.gate_probability = options_.common.gate_probability;
    ekf_options.joseph_form = options_.joseph_form;
    ekf_.emplace(RandomWalkModel{options_.q_position_m2ps}, init->first.head<2>(),
                 init->second.topLeftCorner<2, 2>(), ekf_options);
    t_filter_ = group.t;
    last_fix_t_ = speed_ref_t_ = group.t;
    speed_ref_position_ = ekf_->state();
    if (!options_.common.initial.position) {
      accept(group.ranges.size() + (gnss ? 1 : 0));  // they made the start; not reused
      return;
    }
  }
  if (const double outage = outage_variance(group.t); outage > inflated_variance_) {
    // After an outage the first ranges must be able to pull the state back.
    ekf_->reset(ekf_->state(),
                ekf_->covariance() + (outage - inflated_variance_) * filter::Matrix<2>::Identity());
    inflated_variance_ = outage;
  }
  ekf_->predict({}, group.t - t_filter_);  // S eq. (11)–(12)
  t_filter_ = group.t;
  song::PositionRangeMeasurement measurement;
  measurement.geometry = options_.common.geometry;
  measurement.yaw_rad = latest_compass().value_or(0.0);
  if (!options_.common.sequential_updates) {
    measurement.ranges = group.ranges;  // S eq. (13)–(15), stacked
    if (!group.ranges.empty()) apply(measurement);
  } else {
    for (const auto& range : group.ranges) {
      measurement.ranges = {range};
      apply(measurement);
    }
  }
  if (gnss) {
    if (options_.use_gnss) {
      if (update_gnss(*ekf_, *group.gnss)) record_fix(t_filter_);
    } else {
      ignore(reasons::kGnssOff);
    }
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
  if (const double outage = outage_variance(t); outage > inflated_variance_) {
    estimate.covariance += (outage - inflated_variance_) * filter::Matrix<2>::Identity();
  }
  estimate.signals_used = signals_since_output_;
  signals_since_output_ = 0;
  return estimate;
}

std::unique_ptr<Estimator> make_rfid_ekf_estimator(const EstimatorContext& context,
                                                   const YAML::Node& config) {
  return std::make_unique<RfidEkfEstimator>(context, RfidEkfOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
