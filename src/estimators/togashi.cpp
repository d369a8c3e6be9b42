// The `togashi` estimator's hooks on the event pipeline (T Tab. I): receptions and IMU
// samples in, one epoch every estimation_interval_s: eq. (2)-(5) (togashi_fix.cpp) with the
// velocity of the track (togashi_motion.cpp), the eq. (6)-(7) blend and the lane. The checks,
// look-ups and the epoch schedule are the pipeline's (event_pipeline.cpp). Options:
// togashi_options.cpp.
#include "tagnav/estimators/togashi.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"
#include "togashi_detail.hpp"

namespace tagnav::estimators {
namespace {

// bootstrap_extrapolation: two fixes give a velocity (the fit's slope).
constexpr int kBootstrapExtrapolationFixes = 2;
// Accelerometer noise for the zero-velocity detector when neither the options nor the
// dataset state one: S §6's 0.1 m/s^2 (1 sigma).
constexpr double kDefaultAccelSigmaMps2 = 0.1;

// The pipeline's settings: one epoch every estimation_interval_s from the first event on.
PipelineOptions epoch_schedule(const TogashiOptions& options) {
  options.validate();  // before 1 / estimation_interval_s
  PipelineOptions pipeline;
  pipeline.output_rate_hz = 1.0 / options.estimation_interval_s;
  pipeline.epoch_grid = EpochGrid::kFromFirstEvent;
  return pipeline;
}

double standstill_accel_sigma(const EstimatorContext& context, const TogashiOptions& options) {
  if (options.standstill.accel_sigma_mps2 > 0.0) return options.standstill.accel_sigma_mps2;
  if (context.meta != nullptr && context.meta->imu.noise_sigma > 0.0)
    return context.meta->imu.noise_sigma;
  return kDefaultAccelSigmaMps2;
}

}  // namespace

// --- Estimator --------------------------------------------------------------------------------

TogashiEstimator::TogashiEstimator(const EstimatorContext& context, TogashiOptions options)
    : EventPipeline(context, epoch_schedule(options)),
      options_(std::move(options)),
      imu_(options_.imu),
      standstill_(options_.standstill, standstill_accel_sigma(context, options_),
                  options_.imu.gravity_mps2) {
  if (context.meta == nullptr || context.meta->antennas.empty()) {
    throw Error("dataset.yaml", 0, "antennas", "the togashi method needs the antenna lever arms");
  }
  if (context.tags == nullptr) {
    throw Error("tags.csv", 0, "tag_id", "the togashi method needs the tag database");
  }
  if (context.ranging == nullptr && context.meta->rssi_unit != io::RssiUnit::kDbm) {
    throw Error("dataset.yaml", 0, "rssi_unit",
                "T eq. (1) (free space) needs RSSI in dBm; give a ranging model for this unit");
  }
  lever_arms_ = context.meta->antennas;
  if (options_.min_antennas > static_cast<int>(lever_arms_.size())) {
    throw Error("", 0, "min_antennas",
                "is " + std::to_string(options_.min_antennas) + " but the vehicle has " +
                    std::to_string(lever_arms_.size()) + " antennas");
  }
}

double TogashiEstimator::distance_from_rssi(double rssi, const site::Tag& tag) const {
  double distance = 0.0;
  if (context().ranging != nullptr) {
    distance = context().ranging->distance(rssi);
  } else {
    const double r1 = options_.use_tag_r1 && tag.r1 ? *tag.r1 : options_.r1_dbm;
    distance = std::pow(10.0, (r1 - rssi) / 20.0);  // T eq. (1)
  }
  return std::max(distance, options_.min_distance_m);
}

void TogashiEstimator::ingest(const TagReading& reading) {
  // The pipeline resolved the tag (T Tab. I line 1) and the antenna.
  const double distance = distance_from_rssi(reading.record.rssi, *reading.tag);
  if (!std::isfinite(distance)) {
    reject(reasons::kNoDistanceFromRssi);
    return;
  }
  receptions_.push_back(Reception{reading.record.t, reading.record.antenna,
                                  reading.tag->position_enu, distance, std::log(distance)});
  accept();
}

void TogashiEstimator::on_imu(const io::ImuRecord& imu) {
  imu_.add(imu);  // finite and in time order: the pipeline checked it
  standstill_.add(imu);
  accept();
}

void TogashiEstimator::on_odometry(const io::OdometryRecord&) {
  ignore(reasons::kNotUsedByTogashi);  // T's car has no odometer
}

void TogashiEstimator::on_group(const EventGroup& group) {
  for (const TagReading& reading : group.rfid) ingest(reading);
  if (group.wheel_speed_mps) {
    if (options_.standstill.enabled) {
      // Only to tell a standing car (T's car has no odometer).
      standstill_.add(io::WheelRecord{group.t, *group.wheel_speed_mps});
      accept();
    } else {
      ignore(reasons::kNotUsedByTogashi);
    }
  }
  // Compass, ranges and GNSS: valid input that T's method does not use (a gyro /
  // accelerometer only, T Table III), so ignored, not rejected (RunSummary).
  ignore(reasons::kNotUsedByTogashi,
         group.ranges.size() + (group.compass_yaw_rad ? 1 : 0) + (group.gnss ? 1 : 0));
}

std::optional<Estimate> TogashiEstimator::estimate_at(double t) { return run_epoch(t); }

void TogashiEstimator::on_epochs_skipped(std::size_t count) {
  no_fix_reasons_["input_gap"] += count;
}

std::string TogashiEstimator::not_started_reason() const {
  if (summary().epochs > 0) return {};
  std::pair<std::string, std::size_t> top{"", 0};
  for (const auto& [reason, count] : no_fix_reasons_) {
    if (count > top.second) top = {reason, count};
  }
  std::string why = "no estimate from " + std::to_string(summary().events_accounted()) + " events";
  if (top.second > 0) {
    why += " (" + std::to_string(summary().epochs_without_fix) + " epochs without fix, " +
           std::to_string(top.second) + " of them: " + top.first + ")";
  }
  return why;
}

void TogashiEstimator::no_fix(TogashiEpoch& epoch, const std::string& reason) {
  epoch.fix = false;
  epoch.no_fix_reason = reason;
  ++no_fix_reasons_[reason];
  epochs_.push_back(std::move(epoch));
}

std::optional<Estimate> TogashiEstimator::run_epoch(double t) {
  const std::size_t antenna_count = lever_arms_.size();
  TogashiEpoch epoch;
  epoch.t = t;
  epoch.signals_per_antenna.assign(antenna_count, 0);
  epoch.antenna_valid.assign(antenna_count, false);
  epoch.antenna_enu.assign(antenna_count, Eigen::Vector3d::Zero());

  // Re-compensating the bootstrap re-solves fixes up to track_window_s old with the full
  // reception window, so their receptions are kept that much longer.
  const double longest_window =
      std::max({options_.reception_window_s, options_.bootstrap_window_s,
                options_.standstill.enabled ? options_.standstill.reception_window_s : 0.0}) +
      (options_.recompensate_bootstrap ? options_.track_window_s : 0.0);
  while (!receptions_.empty() && receptions_.front().t <= t - longest_window)
    receptions_.pop_front();
  while (!track_.empty() && track_.front().t < t - options_.track_window_s) track_.pop_front();

  Motion motion;
  bool tracking = false;
  if (options_.compensate_displacement) {
    bool have_track = estimate_motion(t, motion, options_.track_min_fixes);
    if (have_track && options_.recompensate_bootstrap &&
        options_.velocity_source == TogashiVelocitySource::kTrack) {
      epoch.recompensation_iterations =
          recompensate_bootstrap_fixes(t, motion, epoch.recompensation_change_m);
    }
    tracking = options_.velocity_source == TogashiVelocitySource::kTrack
                   ? have_track
                   : propagate_velocity(t, have_track, motion);
  }
  // Zero-velocity detection: a still IMU says "standing" only together with a small velocity
  // in use (a steady cruise is still too); a wheel at 0 says it alone.
  const bool stopped =
      standstill_.update(t, tracking, tracking ? velocity_at(t, motion).head<2>().norm() : 0.0);
  if (!stopped) stop_fixes_ = 0;
  epoch.bootstrap = options_.compensate_displacement && !tracking && !stopped;
  const double window = epoch.bootstrap ? options_.bootstrap_window_s : options_.reception_window_s;
  if (options_.require_imu && !imu_.covers(t, t)) {
    no_fix(epoch, "no_imu");
    return std::nullopt;
  }
  if (stopped) return run_stopped_epoch(t, epoch);
  if (tracking && imu_.covers(t - options_.reception_window_s, t)) {
    epoch.window_displacement_enu = motion_displacement(t - options_.reception_window_s, t, motion);
    epoch.has_window_displacement = true;
  }

  const FixSolution solution = solve_fix(t, window, tracking, motion, epoch);
  if (!solution.ok) {
    no_fix(epoch, solution.reason);
    return std::nullopt;
  }

  // T eq. (6)-(7): blend with the dead-reckoned previous final position. A final position
  // made without a track (bootstrap) lags by the reception age, so the blend restarts (eq. 6).
  Eigen::Vector3d final_position = solution.centre;
  Motion extrapolation;
  if (epoch.bootstrap && options_.bootstrap_extrapolation &&
      estimate_motion(t, extrapolation, kBootstrapExtrapolationFixes) &&
      imu_.covers(solution.track_fix.mean_reception_t, t)) {
    // A bootstrap fix is, uncompensated, where the car was at the weighted mean reception
    // time T_k (~ half the bootstrap window ago): carried to t_n with a velocity fitted on
    // the fixes so far (too few for eq. (2), enough to undo most of the lag).
    final_position = solution.centre +
                     motion_displacement(solution.track_fix.mean_reception_t, t, extrapolation);
    epoch.bootstrap_extrapolated = true;
  }
  // Uncertainty (docs/methods/togashi.md, "Uncertainty"): a bootstrap epoch's lag depends on
  // a speed not known yet, so it states no covariance.
  Eigen::Matrix2d covariance = solution.covariance;
  if (options_.dead_reckoning_blend && have_final_ && final_tracking_ && tracking &&
      t - final_t_ <= options_.max_blend_gap_s && imu_.covers(final_t_, t)) {
    const Eigen::Vector3d displacement = motion_displacement(final_t_, t, motion);
    final_position = togashi::blend_with_dead_reckoning(solution.centre, final_enu_, displacement);
    // Eq. (7) averages C' with C''(t_n-1) + v: two estimates whose errors share tags and
    // velocity, so the average is not trusted to shrink them; (P_a + P_b) / 2 bounds the
    // covariance of the mean of two errors of any correlation.
    const double dt = t - final_t_;
    covariance =
        0.5 * (solution.covariance + final_covariance_ + dt * dt * motion.velocity_covariance);
  }

  epoch.fix_enu = solution.centre;
  const Eigen::Vector3d velocity = tracking ? velocity_at(t, motion) : Eigen::Vector3d::Zero();
  return emit(t, final_position, solution.yaw, velocity, tracking, covariance, tracking,
              solution.signals_used, tracking, solution.track_fix, epoch);
}

Eigen::Vector3d TogashiEstimator::velocity_at(double t, const Motion& motion) const {
  return motion.velocity_ref +
         togashi::detail::rotate_z(motion.yaw_offset, imu_.velocity_change_level(motion.t_ref, t));
}

std::optional<Estimate> TogashiEstimator::run_stopped_epoch(double t, TogashiEpoch& epoch) {
  epoch.stopped = true;
  // Only receptions since the stop began: they need no eq. (2) displacement (the car has not
  // moved), so up to the tags' transmit interval of them are used unmoved.
  const double window = std::min(options_.standstill.reception_window_s, t - standstill_.since());
  const Motion standing;
  FixSolution solution = solve_fix(t, window, false, standing, epoch);
  if (!solution.ok) {
    no_fix(epoch, solution.reason);
    return std::nullopt;
  }
  solution.track_fix.compensated = true;  // eq. (2) applied exactly: a zero displacement
  if (stop_fixes_ == 0) {
    stop_weight_sum_ = 0.0;
    stop_position_sum_.setZero();
    stop_sin_sum_ = stop_cos_sum_ = 0.0;
    stop_covariance_sum_.setZero();
  }
  // The fixes of one stop are averaged, not walked, each weighted by its receptions (the
  // first fixes of a stop have a shorter window and fewer of them). Their errors come mostly
  // from the same tags and overlapping receptions and do not average out, so the covariance
  // is their weighted mean, not divided by their number.
  const double weight = static_cast<double>(std::max(solution.signals_used, 1));
  ++stop_fixes_;
  stop_weight_sum_ += weight;
  stop_position_sum_ += weight * solution.centre;
  stop_sin_sum_ += weight * std::sin(solution.yaw);
  stop_cos_sum_ += weight * std::cos(solution.yaw);
  stop_covariance_sum_ += weight * solution.covariance;
  const Eigen::Vector3d position = stop_position_sum_ / stop_weight_sum_;
  const double yaw = std::atan2(stop_sin_sum_, stop_cos_sum_);
  if (options_.velocity_source == TogashiVelocitySource::kImuPropagated) {
    // The carried velocity restarts from the known zero when the car moves off.
    have_velocity_ = true;
    velocity_t_ = t;
    velocity_enu_.setZero();
  }
  epoch.fix_enu = solution.centre;
  return emit(t, position, yaw, Eigen::Vector3d::Zero(), true,
              stop_covariance_sum_ / stop_weight_sum_, true, solution.signals_used, true,
              solution.track_fix, epoch);
}

Estimate TogashiEstimator::emit(double t, const Eigen::Vector3d& position, double yaw,
                                const Eigen::Vector3d& velocity, bool has_velocity,
                                const Eigen::Matrix2d& covariance, bool has_covariance,
                                int signals_used, bool tracking, const TrackFix& track_fix,
                                TogashiEpoch& epoch) {
  Estimate estimate;
  estimate.t = t;
  estimate.position = position;
  estimate.has_yaw = true;
  estimate.yaw = yaw;
  if (has_velocity) {
    estimate.has_velocity = true;
    estimate.velocity = velocity.head<2>();
  }
  if (has_covariance && covariance.allFinite()) {
    estimate.has_covariance = true;
    estimate.covariance = 0.5 * (covariance + covariance.transpose());
  }
  estimate.signals_used = signals_used;
  if (context().road != nullptr) {
    const LaneRecognition lane = recognise_lane(*context().road, position, options_.lane_sigma_m);
    estimate.lane = lane.lane;
    estimate.lane_prob = lane.lane >= 0 ? lane.probability : 0.0;
  }
  track_.push_back(track_fix);
  have_final_ = true;
  final_tracking_ = tracking;
  final_t_ = t;
  final_enu_ = position;
  final_covariance_ = estimate.covariance;
  epoch.fix = true;
  epoch.final_enu = position;
  epochs_.push_back(std::move(epoch));
  return estimate;
}

std::unique_ptr<Estimator> make_togashi_estimator(const EstimatorContext& context,
                                                  const YAML::Node& config) {
  return std::make_unique<TogashiEstimator>(context, TogashiOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
