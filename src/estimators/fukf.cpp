#include "tagnav/estimators/fukf.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/filter/federated.hpp"

namespace tagnav::estimators {

void FukfOptions::validate() const {
  common.validate();
  process_noise.validate();
  sigma_points.validate(song::kStateDim);
  song::validate_sensor_noise(wheel_sigma_mps, compass_sigma_rad, nonholonomic_sigma_mps);
  for (const auto& [field, betas] :
       {std::pair{"beta_few_tags", beta_few_tags}, std::pair{"beta_many_tags", beta_many_tags}}) {
    const std::array<double, 2> values = {betas(0), betas(1)};
    if (!filter::InformationSharing::valid(values)) {
      throw Error("", 0, field,
                  "expected [beta1, beta2], each in (0, 1], summing to 1 (S eq. 35, beta_m = 0)");
    }
  }
  if (tag_threshold < 0) throw Error("", 0, "tag_threshold", "expected >= 0");
  if (!(beta_window_s > 0.0) || !std::isfinite(beta_window_s)) {
    throw Error("", 0, "beta_window_s", "expected > 0 [s]");
  }
}

FukfOptions FukfOptions::from_yaml(const YAML::Node& node) {
  FukfOptions options;
  song::OptionReader reader(node, "");
  reader.read_common(options.common);
  reader.read_motion_noise(options.process_noise);
  reader.read_sensor_noise(options.wheel_sigma_mps, options.compass_sigma_rad,
                           options.nonholonomic_sigma_mps);
  reader.read_switches(options.sensors);
  reader.read("beta_few_tags", options.beta_few_tags);
  reader.read("beta_many_tags", options.beta_many_tags);
  reader.read("tag_threshold", options.tag_threshold);
  reader.read("beta_window_s", options.beta_window_s);
  {
    song::OptionReader ukf = reader.child("ukf");
    ukf.read("alpha", options.sigma_points.alpha);
    ukf.read("beta", options.sigma_points.beta);
    ukf.read("kappa", options.sigma_points.kappa);
    ukf.finish();
  }
  reader.finish();
  options.validate();
  return options;
}

FukfEstimator::FukfEstimator(const EstimatorContext& context, const FukfOptions& options)
    : SongDriver(context, options.common), options_(options) {
  options_.validate();
  const song::InitialState& initial = options_.common.initial;
  if (options_.sensors.use_ranges ||
      (!initial.position && initial.start != song::StartSource::kGnss)) {
    require_range_conversion(!options_.sensors.use_ranges);
  }
  betas_ = options_.beta_few_tags;
}

const char* FukfEstimator::ranges_ignored() const {
  if (options_.sensors.use_ranges) return nullptr;
  const song::InitialState& initial = options_.common.initial;
  if (!locals_ && !initial.position && initial.start != song::StartSource::kGnss) {
    return nullptr;  // the start needs them
  }
  return reasons::kRangesOff;
}

void FukfEstimator::share(const song::State& x, const song::StateMatrix& P,
                          const Eigen::Vector2d& betas) {
  for (int j = 0; j < 2; ++j) {
    auto& local = (*locals_)[static_cast<std::size_t>(j)];
    local.reset(x, filter::InformationSharing::local_covariance<song::kStateDim>(
                       P, betas(j)));  // S eq. (34)
    local.set_process_noise_scale(filter::InformationSharing::process_noise_scale(betas(j)));
  }
  betas_ = betas;
}

void FukfEstimator::predict_to(double t) {
  const double dt = t - t_filter_;
  if (dt > 0.0) {
    const song::MotionInput u = input_at(t_filter_);
    for (int j = 0; j < 2; ++j) {
      auto& local = (*locals_)[static_cast<std::size_t>(j)];
      if (!local.predict(u, dt).ok()) {
        // No Cholesky factor: restart this local filter's covariance from the initial one.
        local.reset(local.state(), P0_ / betas_(j));
        local.predict(u, dt);
      }
    }
  }
  t_filter_ = std::max(t_filter_, t);
}

bool FukfEstimator::initialise(double t) {
  const auto init = initial_state(t);
  if (!init) return false;
  filter::UkfOptions ukf_options;
  ukf_options.sigma = options_.sigma_points;
  ukf_options.gate_probability = options_.common.gate_probability;
  song::MotionModel model;
  model.noise_options = options_.process_noise;
  P0_ = init->second;
  locals_.emplace(std::array<LocalFilter, 2>{LocalFilter(model, init->first, P0_, ukf_options),
                                             LocalFilter(model, init->first, P0_, ukf_options)});
  share(init->first, P0_, options_.beta_few_tags);
  t_filter_ = t;
  return true;
}

bool FukfEstimator::started_at(double t) {
  return locals_ || (options_.common.initial.position && initialise(t));
}

void FukfEstimator::on_imu(const io::ImuRecord& imu) {
  if (!options_.sensors.use_imu) {
    ignore(reasons::kImuOff);
    return;
  }
  if (!started_at(imu.t)) {
    ignore(reasons::kBeforeInitialisation);
  } else {
    predict_to(imu.t);
    accept();
  }
  hold_input(imu);
}

void FukfEstimator::on_odometry(const io::OdometryRecord& odometry) {
  // The yaw rate drives both local filters (input_at); the speed is a wheel measurement of
  // local filter 2 (S eq. 20).
  if (!started_at(odometry.t)) {
    ignore(reasons::kBeforeInitialisation);
    hold_input(odometry);
    return;
  }
  predict_to(odometry.t);
  hold_input(odometry);
  if (!options_.sensors.use_wheel) {
    accept();  // the yaw rate alone
    return;
  }
  song::FusionMeasurement wheel;
  wheel.wheel_sigma_mps = options_.wheel_sigma_mps;
  wheel.has_wheel = true;
  wheel.wheel_speed_mps = odometry.speed_mps;
  wheel.has_nonholonomic = options_.nonholonomic_sigma_mps > 0.0;  // not in S
  wheel.nonholonomic_sigma_mps = options_.nonholonomic_sigma_mps;
  apply(1, wheel, 1);
}

void FukfEstimator::apply_gnss(const io::GnssRecord& fix) {
  song::GnssPositionMeasurement<song::kStateDim> gnss;
  gnss.position_enu = fix.position.head<2>();
  gnss.sigma_m = fix.sigma_h_m > 0.0 ? fix.sigma_h_m : options_.common.gnss_sigma_m;
  auto& local = (*locals_)[0];  // the position sensors' filter
  const double p = options_.common.gnss_gate_probability;
  if (p > 0.0 && gnss.nis(local.state(), local.covariance()) > song::chi_square_2dof_gate(p)) {
    reject(reasons::kGnssGated);
    return;
  }
  account_update(song::update_with_measured(local, gnss), 1);
}

void FukfEstimator::apply(int j, const song::FusionMeasurement& measurement, std::size_t events) {
  if (measurement.size() == 0) return;
  auto& local = (*locals_)[static_cast<std::size_t>(j)];
  if (account_update(song::update_with_measured(local, measurement), events)) {
    signals_since_output_ += static_cast<int>(measurement.ranges.size());
  }
}

void FukfEstimator::on_measurements(const Group& group) {
  if (!locals_) {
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
  song::FusionMeasurement rfid;  // local filter 1, S eq. (19)
  rfid.geometry = options_.common.geometry;
  if (options_.sensors.use_ranges) {
    rfid.ranges = group.ranges;
  } else {
    ignore(reasons::kRangesOff, group.ranges.size());
  }
  song::FusionMeasurement vehicle;  // local filter 2, S eq. (20)
  vehicle.wheel_sigma_mps = options_.wheel_sigma_mps;
  vehicle.compass_sigma_rad = options_.compass_sigma_rad;
  if (group.wheel_speed_mps) {
    if (options_.sensors.use_wheel) {
      vehicle.has_wheel = true;
      vehicle.wheel_speed_mps = *group.wheel_speed_mps;
      vehicle.has_nonholonomic = options_.nonholonomic_sigma_mps > 0.0;  // not in S
      vehicle.nonholonomic_sigma_mps = options_.nonholonomic_sigma_mps;
    } else {
      ignore(reasons::kWheelOff);
    }
  }
  if (group.compass_yaw_rad) {
    if (options_.sensors.use_compass) {
      vehicle.has_compass = true;
      vehicle.compass_yaw_rad = *group.compass_yaw_rad;
    } else {
      ignore(reasons::kCompassOff);
    }
  }
  if (group.gnss) {
    if (options_.sensors.use_gnss) {
      apply_gnss(*group.gnss);
    } else {
      ignore(reasons::kGnssOff);
    }
  }
  if (!options_.common.sequential_updates) {
    apply(0, rfid, rfid.ranges.size());
    apply(1, vehicle, vehicle.events());
    return;
  }
  for (const auto& range : rfid.ranges) {
    song::FusionMeasurement single = rfid;
    single.ranges = {range};
    apply(0, single, 1);
  }
  if (vehicle.has_wheel) {
    song::FusionMeasurement wheel = vehicle;
    wheel.has_compass = false;
    apply(1, wheel, 1);
  }
  if (vehicle.has_compass) {
    vehicle.has_wheel = false;
    vehicle.has_nonholonomic = false;
    apply(1, vehicle, 1);
  }
}

std::optional<Estimate> FukfEstimator::estimate_at(double t) {
  if (!locals_) return std::nullopt;
  predict_to(t);  // both local filters to the fusion time
  const std::array<filter::LocalEstimate<song::kStateDim>, 2> locals = {
      filter::LocalEstimate<song::kStateDim>{(*locals_)[0].state(), (*locals_)[0].covariance()},
      filter::LocalEstimate<song::kStateDim>{(*locals_)[1].state(), (*locals_)[1].covariance()}};
  const auto fused = filter::fuse_estimates<song::kStateDim>(
      locals, [](int i) { return song::MotionModel::is_angle(i); });  // S eq. (36)-(37)
  if (!fused.ok()) {
    // Keep the better-conditioned local estimate and restart both from it.
    share((*locals_)[1].state(), P0_, betas_);
    return std::nullopt;
  }
  // S §5.4's rule on the number of tags measured in the last RFID cycle.
  std::vector<io::TagId> tags;
  for (const auto& range : recent_ranges(t, options_.beta_window_s)) tags.push_back(range.tag_id);
  std::sort(tags.begin(), tags.end());
  const auto distinct = std::unique(tags.begin(), tags.end()) - tags.begin();
  const Eigen::Vector2d betas =
      distinct < options_.tag_threshold ? options_.beta_few_tags : options_.beta_many_tags;
  share(fused.x, fused.P, betas);  // reset from the master, S eq. (34)
  Estimate estimate = song::make_estimate(
      t, fused.x, fused.P, options_.common.geometry.vehicle_height_m, signals_since_output_);
  signals_since_output_ = 0;
  return estimate;
}

std::unique_ptr<Estimator> make_fukf_estimator(const EstimatorContext& context,
                                               const YAML::Node& config) {
  return std::make_unique<FukfEstimator>(context, FukfOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
