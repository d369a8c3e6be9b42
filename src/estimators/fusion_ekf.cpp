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
  reader.read("use_ranges", options.use_ranges);
  reader.read("use_wheel", options.use_wheel);
  reader.read("use_compass", options.use_compass);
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
  // dr needs ranges too unless the initial position is given: it starts from a multilateration fix.
  if (options_.use_ranges || !options_.common.initial.position) {
    require_range_conversion(!options_.use_ranges);
  }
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
bool FusionFilterEstimator<Filter>::on_imu(const io::ImuRecord& imu) {
  // A configured initial state starts the filter at the first event; an automatic one waits
  // for a multilateration fix (on_group).
  if (!filter_ && !(options_.common.initial.position && initialise(imu.t))) {
    ignore("before initialisation");
    return false;
  }
  predict_to(imu.t);
  accept();
  return true;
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
void FusionFilterEstimator<Filter>::on_group(const Group& group) {
  if (!filter_) {
    if (!initialise(group.t)) {
      ignore("before initialisation", group.events());
      return;
    }
    if (!options_.common.initial.position) {
      accept(group.events());  // these ranges made the initial fix; not reused as an update
      return;
    }
  }
  predict_to(group.t);
  song::FusionMeasurement stacked;  // S eq. (17): one stacked update per timestamp
  stacked.geometry = options_.common.geometry;
  stacked.wheel_sigma_mps = options_.wheel_sigma_mps;
  stacked.compass_sigma_rad = options_.compass_sigma_rad;
  if (options_.use_ranges) {
    stacked.ranges = group.ranges;
  } else {
    // dr by design, fusion-ekf with use_ranges: false by configuration.
    ignore(name_ == "dr" ? "ranges not used by dr" : "ranges not used by configuration",
           group.ranges.size());
  }
  if (group.wheel_speed_mps) {
    if (options_.use_wheel) {
      stacked.has_wheel = true;
      stacked.wheel_speed_mps = *group.wheel_speed_mps;
      stacked.has_nonholonomic = options_.nonholonomic_sigma_mps > 0.0;  // not in S
      stacked.nonholonomic_sigma_mps = options_.nonholonomic_sigma_mps;
    } else {
      ignore("wheel not used by configuration");
    }
  }
  if (group.compass_yaw_rad) {
    if (options_.use_compass) {
      stacked.has_compass = true;
      stacked.compass_yaw_rad = *group.compass_yaw_rad;
    } else {
      ignore("compass not used by configuration");
    }
  }
  if (!options_.common.sequential_updates) {
    apply(stacked, stacked.events());
    return;
  }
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
