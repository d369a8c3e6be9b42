#include "tagnav/estimators/fusion_ekf.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::estimators {

void FusionEkfOptions::validate() const {
  common.validate();
  process_noise.validate();
  song::validate_sensor_noise(wheel_sigma_mps, compass_sigma_rad, nonholonomic_sigma_mps);
  sigma_points.validate(song::kStateDim);
}

FusionEkfOptions FusionEkfOptions::read(const YAML::Node& node, bool ukf) {
  FusionEkfOptions options;
  song::OptionReader reader(node, "");
  reader.read_common(options.common);
  reader.read_motion_noise(options.process_noise);
  reader.read_sensor_noise(options.wheel_sigma_mps, options.compass_sigma_rad,
                           options.nonholonomic_sigma_mps);
  reader.read_switches(options.sensors);
  if (ukf) {
    song::OptionReader sigma = reader.child("ukf");
    sigma.read("alpha", options.sigma_points.alpha);
    sigma.read("beta", options.sigma_points.beta);
    sigma.read("kappa", options.sigma_points.kappa);
    sigma.finish();
  } else {
    reader.read("joseph_form", options.joseph_form);
  }
  reader.finish();
  options.validate();
  return options;
}

FusionEkfOptions FusionEkfOptions::from_yaml(const YAML::Node& node) { return read(node, false); }

FusionEkfOptions FusionEkfOptions::ukf_from_yaml(const YAML::Node& node) {
  return read(node, true);
}

template <class Filter>
FusionFilterEstimator<Filter>::FusionFilterEstimator(const EstimatorContext& context,
                                                     const FusionEkfOptions& options,
                                                     std::string name)
    : SongDriver(context, options.common), options_(options), name_(std::move(name)) {
  options_.validate();
  // dr needs ranges too unless the start is given or comes from GNSS: it starts from a
  // multilateration fix.
  const song::InitialState& initial = options_.common.initial;
  if (options_.sensors.use_ranges ||
      (!initial.position && initial.start != song::StartSource::kGnss)) {
    require_range_conversion(!options_.sensors.use_ranges);
  }
}

template <class Filter>
const char* FusionFilterEstimator<Filter>::ranges_ignored() const {
  if (options_.sensors.use_ranges) return nullptr;
  const song::InitialState& initial = options_.common.initial;
  const bool start_needs_ranges =
      !filter_ && !initial.position && initial.start != song::StartSource::kGnss;
  if (start_needs_ranges) return nullptr;
  // dr by design, fusion-ekf with use_ranges: false by configuration.
  return is_dr() ? reasons::kRangesNotUsedByDr : reasons::kRangesOff;
}

template <class Filter>
void FusionFilterEstimator<Filter>::predict_to(double t) {
  const double dt = t - t_filter_;
  if (dt > 0.0) {
    // Zero-order hold: the input valid at the start of the interval.
    const auto result = filter_->predict(input_at(t_filter_), dt);
    if (!result.ok()) {
      // Cannot happen with finite inputs; keep the state and restart the covariance.
      const auto init = initial_state(t);
      if (init) filter_->reset(filter_->state(), init->second);
    }
  }
  t_filter_ = std::max(t_filter_, t);
}

template <class Filter>
bool FusionFilterEstimator<Filter>::initialise(double t) {
  const auto init = initial_state(t);
  if (!init) return false;
  song::MotionModel model;
  model.noise_options = options_.process_noise;
  if constexpr (std::is_same_v<Filter, filter::Ukf<song::MotionModel>>) {
    filter::UkfOptions ukf_options;
    ukf_options.sigma = options_.sigma_points;
    ukf_options.gate_probability = options_.common.gate_probability;
    filter_.emplace(model, init->first, init->second, ukf_options);
  } else {
    filter::EkfOptions ekf_options;
    ekf_options.gate_probability = options_.common.gate_probability;
    ekf_options.joseph_form = options_.joseph_form;
    filter_.emplace(model, init->first, init->second, ekf_options);
  }
  t_filter_ = t;
  return true;
}

template <class Filter>
bool FusionFilterEstimator<Filter>::started_at(double t) {
  // A configured initial state starts the filter at the first event; an automatic one waits
  // for a GNSS or multilateration fix (on_measurements).
  return filter_ || (options_.common.initial.position && initialise(t));
}

template <class Filter>
void FusionFilterEstimator<Filter>::on_imu(const io::ImuRecord& imu) {
  if (!options_.sensors.use_imu) {
    ignore(reasons::kImuOff);
    return;
  }
  if (!started_at(imu.t)) {
    ignore(reasons::kBeforeInitialisation);
  } else {
    predict_to(imu.t);  // with the previous input (zero-order hold)
    accept();
  }
  hold_input(imu);
}

template <class Filter>
song::FusionMeasurement FusionFilterEstimator<Filter>::wheel_measurement(double speed_mps) const {
  song::FusionMeasurement wheel;
  wheel.wheel_sigma_mps = options_.wheel_sigma_mps;
  wheel.has_wheel = true;
  wheel.wheel_speed_mps = speed_mps;
  wheel.has_nonholonomic = options_.nonholonomic_sigma_mps > 0.0;  // not in S
  wheel.nonholonomic_sigma_mps = options_.nonholonomic_sigma_mps;
  return wheel;
}

template <class Filter>
void FusionFilterEstimator<Filter>::on_odometry(const io::OdometryRecord& odometry) {
  // Odometry without an accelerometer: its yaw rate drives the heading (input_at), its
  // speed is a wheel measurement at its own time.
  if (!started_at(odometry.t)) {
    ignore(reasons::kBeforeInitialisation);
    hold_input(odometry);
    return;
  }
  predict_to(odometry.t);
  hold_input(odometry);
  if (options_.sensors.use_wheel) {
    apply(wheel_measurement(odometry.speed_mps), 1);
  } else {
    accept();  // the yaw rate alone
  }
}

template <class Filter>
void FusionFilterEstimator<Filter>::apply(const song::FusionMeasurement& measurement,
                                          std::size_t events) {
  if (measurement.size() == 0) return;
  if (account_update(song::update_with_measured(*filter_, measurement), events)) {
    signals_since_output_ += static_cast<int>(measurement.ranges.size());
  }
}

template <class Filter>
void FusionFilterEstimator<Filter>::apply_gnss(const io::GnssRecord& fix) {
  song::GnssPositionMeasurement<song::kStateDim> gnss;
  gnss.position_enu = fix.position.head<2>();
  gnss.sigma_m = fix.sigma_h_m > 0.0 ? fix.sigma_h_m : options_.common.gnss_sigma_m;
  const double p = options_.common.gnss_gate_probability;
  if (p > 0.0 &&
      gnss.nis(filter_->state(), filter_->covariance()) > song::chi_square_2dof_gate(p)) {
    reject(reasons::kGnssGated);
    return;
  }
  account_update(song::update_with_measured(*filter_, gnss), 1);
}

template <class Filter>
void FusionFilterEstimator<Filter>::on_measurements(const Group& group) {
  if (!filter_) {
    if (!initialise(group.t)) {
      ignore(reasons::kBeforeInitialisation, group.events());
      return;
    }
    if (!options_.common.initial.position) {
      accept(group.events());  // these ranges / this fix made the start; not reused
      return;
    }
  }
  predict_to(group.t);
  song::FusionMeasurement stacked;  // S eq. (17): one stacked update per timestamp
  stacked.geometry = options_.common.geometry;
  stacked.wheel_sigma_mps = options_.wheel_sigma_mps;
  stacked.compass_sigma_rad = options_.compass_sigma_rad;
  if (options_.sensors.use_ranges) {
    stacked.ranges = group.ranges;
  } else {
    ignore(is_dr() ? reasons::kRangesNotUsedByDr : reasons::kRangesOff, group.ranges.size());
  }
  if (group.wheel_speed_mps) {
    if (options_.sensors.use_wheel) {
      stacked.has_wheel = true;
      stacked.wheel_speed_mps = *group.wheel_speed_mps;
      stacked.has_nonholonomic = options_.nonholonomic_sigma_mps > 0.0;  // not in S
      stacked.nonholonomic_sigma_mps = options_.nonholonomic_sigma_mps;
    } else {
      ignore(reasons::kWheelOff);
    }
  }
  if (group.compass_yaw_rad) {
    if (options_.sensors.use_compass) {
      stacked.has_compass = true;
      stacked.compass_yaw_rad = *group.compass_yaw_rad;
    } else {
      ignore(reasons::kCompassOff);
    }
  }
  if (!options_.common.sequential_updates) {
    apply(stacked, stacked.events());
  } else {
    // Sequential option: one row at a time, each relinearised at the updated state.
    for (const auto& range : stacked.ranges) {
      song::FusionMeasurement single;
      single.geometry = stacked.geometry;
      single.ranges = {range};
      apply(single, 1);
    }
    song::FusionMeasurement rest = stacked;
    rest.ranges.clear();
    if (rest.has_wheel) {
      song::FusionMeasurement wheel = rest;  // with the non-holonomic row when on
      wheel.has_compass = false;
      apply(wheel, 1);
    }
    if (rest.has_compass) {
      rest.has_wheel = false;
      rest.has_nonholonomic = false;
      apply(rest, 1);
    }
  }
  if (group.gnss) {
    if (is_dr()) {
      ignore(reasons::kGnssNotUsedByDr);  // dead reckoning: GNSS only for the start
    } else if (!options_.sensors.use_gnss) {
      ignore(reasons::kGnssOff);
    } else {
      apply_gnss(*group.gnss);
    }
  }
}

template <class Filter>
std::optional<Estimate> FusionFilterEstimator<Filter>::estimate_at(double t) {
  if (!filter_) return std::nullopt;
  Filter ahead = *filter_;
  if (t > t_filter_) ahead.predict(input_at(t_filter_), t - t_filter_);
  Estimate estimate =
      song::make_estimate(t, ahead.state(), ahead.covariance(),
                          options_.common.geometry.vehicle_height_m, signals_since_output_);
  signals_since_output_ = 0;
  return estimate;
}

template class FusionFilterEstimator<filter::Ekf<song::MotionModel>>;
template class FusionFilterEstimator<filter::Ukf<song::MotionModel>>;

std::unique_ptr<Estimator> make_fusion_ekf_estimator(const EstimatorContext& context,
                                                     const YAML::Node& config) {
  return std::make_unique<FusionEkfEstimator>(context, FusionEkfOptions::from_yaml(config));
}

std::unique_ptr<Estimator> make_fusion_ukf_estimator(const EstimatorContext& context,
                                                     const YAML::Node& config) {
  return std::make_unique<FusionUkfEstimator>(context, FusionEkfOptions::ukf_from_yaml(config));
}

}  // namespace tagnav::estimators
