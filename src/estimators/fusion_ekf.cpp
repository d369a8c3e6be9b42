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
  standstill.validate();
  song::validate_sensor_noise(wheel_sigma_mps, compass_sigma_rad, nonholonomic_sigma_mps);
  sigma_points.validate(song::kStateDim);
}

FusionEkfOptions FusionEkfOptions::read(const YAML::Node& node, bool ukf) {
  FusionEkfOptions options;
  song::OptionReader reader(node, "");
  reader.read_filter(options);
  if (ukf) {
    reader.read_sigma_points(options.sigma_points.alpha, options.sigma_points.beta,
                             options.sigma_points.kappa);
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
    : FilterDriver(context, (options.validate(), options.common),
                   sensors_of(options, name == "dr")),
      options_(options),
      name_(std::move(name)) {}

template <class Filter>
void FusionFilterEstimator<Filter>::predict_to(double t) {
  // Zero-order hold: the input valid at the start of the interval, until it expires.
  predict_held(t_filter_, t, [&](const song::MotionInput& u, double dt) {
    const auto result = filter_->predict(u, dt);
    if (!result.ok()) {
      // Cannot happen with finite inputs; keep the state and restart the covariance.
      const auto init = initial_state(t);
      if (init) filter_->reset(filter_->state(), init->second);
    }
  });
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
void FusionFilterEstimator<Filter>::apply(const song::FusionMeasurement& measurement,
                                          std::size_t events) {
  if (measurement.size() == 0) return;
  if (account_update(song::update_with_measured(*filter_, measurement), events)) {
    signals_since_output_ += static_cast<int>(measurement.ranges.size());
  }
}

template <class Filter>
void FusionFilterEstimator<Filter>::update_vehicle(const song::FusionMeasurement& wheel) {
  apply(wheel, wheel.events());
}

template <class Filter>
void FusionFilterEstimator<Filter>::update_group(const song::FusionMeasurement& rows,
                                                 const io::GnssRecord* gnss) {
  if (!options_.common.sequential_updates) {
    apply(rows, rows.events());
  } else {
    // Sequential option: one row at a time, each relinearised at the updated state.
    for_each_row(rows, [&](const song::FusionMeasurement& row, bool) { apply(row, 1); });
  }
  if (gnss) update_gnss(*filter_, *gnss);
}

template <class Filter>
void FusionFilterEstimator<Filter>::update_zero_velocity(
    const song::FusionMeasurement& zero_velocity) {
  static_cast<void>(song::update_with_measured(*filter_, zero_velocity));
}

template <class Filter>
std::optional<Estimate> FusionFilterEstimator<Filter>::estimate_at(double t) {
  if (!filter_) return std::nullopt;
  Filter ahead = *filter_;
  predict_held(t_filter_, t, [&](const song::MotionInput& u, double dt) { ahead.predict(u, dt); });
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
