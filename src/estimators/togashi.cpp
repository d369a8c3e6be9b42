// The `togashi` estimator's event loop (T Tab. I): receptions and IMU samples in, one epoch
// every estimation_interval_s: eq. (2)-(5) (togashi_fix.cpp) with the velocity of the track
// (togashi_motion.cpp), the eq. (6)-(7) blend and the lane. Options: togashi_options.cpp.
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

// Epochs further ahead than this many intervals are skipped in one step (counted as epochs
// without fix), so a corrupt timestamp far in the future cannot make the loop run for ages.
constexpr double kMaxEpochsPerEvent = 1e5;
// bootstrap_extrapolation: two fixes give a velocity (the fit's slope).
constexpr int kBootstrapExtrapolationFixes = 2;
// Accelerometer noise for the zero-velocity detector when neither the options nor the
// dataset state one: S §6's 0.1 m/s^2 (1 sigma).
constexpr double kDefaultAccelSigmaMps2 = 0.1;

double standstill_accel_sigma(const EstimatorContext& context, const TogashiOptions& options) {
  if (options.standstill.accel_sigma_mps2 > 0.0) return options.standstill.accel_sigma_mps2;
  if (context.meta != nullptr && context.meta->imu.noise_sigma > 0.0)
    return context.meta->imu.noise_sigma;
  return kDefaultAccelSigmaMps2;
}

}  // namespace

// --- Estimator --------------------------------------------------------------------------------

TogashiEstimator::TogashiEstimator(const EstimatorContext& context, TogashiOptions options)
    : context_(context),
      options_(std::move(options)),
      imu_(options_.imu),
      standstill_(options_.standstill, standstill_accel_sigma(context, options_),
                  options_.imu.gravity_mps2) {
  options_.validate();
  if (context_.meta == nullptr || context_.meta->antennas.empty()) {
    throw Error("dataset.yaml", 0, "antennas", "the togashi method needs the antenna lever arms");
  }
  if (context_.tags == nullptr) {
    throw Error("tags.csv", 0, "tag_id", "the togashi method needs the tag database");
  }
  if (context_.ranging == nullptr && context_.meta->rssi_unit != io::RssiUnit::kDbm) {
    throw Error("dataset.yaml", 0, "rssi_unit",
                "T eq. (1) (free space) needs RSSI in dBm; give a ranging model for this unit");
  }
  lever_arms_ = context_.meta->antennas;
  if (options_.min_antennas > static_cast<int>(lever_arms_.size())) {
    throw Error("", 0, "min_antennas",
                "is " + std::to_string(options_.min_antennas) + " but the vehicle has " +
                    std::to_string(lever_arms_.size()) + " antennas");
  }
}

double TogashiEstimator::distance_from_rssi(double rssi, const site::Tag& tag) const {
  double distance = 0.0;
  if (context_.ranging != nullptr) {
    distance = context_.ranging->distance(rssi);
  } else {
    const double r1 = options_.use_tag_r1 && tag.r1 ? *tag.r1 : options_.r1_dbm;
    distance = std::pow(10.0, (r1 - rssi) / 20.0);  // T eq. (1)
  }
  return std::max(distance, options_.min_distance_m);
}

void TogashiEstimator::ingest(const io::RfidRecord& record) {
  if (record.antenna < 0 || record.antenna >= static_cast<int>(lever_arms_.size())) {
    ++summary_.rejected["unknown_antenna"];
    return;
  }
  if (!std::isfinite(record.rssi)) {
    ++summary_.rejected["invalid_rssi"];
    return;
  }
  const site::Tag* tag = context_.tags->find(record.tag_id);  // T Tab. I line 1
  if (tag == nullptr) {
    ++summary_.rejected["unknown_tag"];
    return;
  }
  const double distance = distance_from_rssi(record.rssi, *tag);
  if (!std::isfinite(distance)) {
    ++summary_.rejected["invalid_distance"];
    return;
  }
  receptions_.push_back(
      Reception{record.t, record.antenna, tag->position_enu, distance, std::log(distance)});
  ++summary_.events_used;
}

void TogashiEstimator::process(const io::Event& event, std::vector<Estimate>& out) {
  const double t = io::event_time(event);
  if (!std::isfinite(t)) {
    ++summary_.rejected["non_finite_time"];
    return;
  }
  if (started_ && t < last_event_t_) {
    ++summary_.rejected["out_of_order"];
    return;
  }
  if (!started_) {
    started_ = true;
    next_epoch_t_ = t + options_.estimation_interval_s;
  }
  // Epoch t_n uses every event with time <= t_n: it runs once a later event arrives.
  const double ahead = (t - next_epoch_t_) / options_.estimation_interval_s;
  if (ahead > kMaxEpochsPerEvent) {
    const double skipped = std::floor(ahead);
    summary_.epochs_without_fix += static_cast<std::size_t>(skipped);
    no_fix_reasons_["input_gap"] += static_cast<std::size_t>(skipped);
    next_epoch_t_ += skipped * options_.estimation_interval_s;
  }
  while (t > next_epoch_t_) {
    run_epoch(next_epoch_t_, out);
    next_epoch_t_ += options_.estimation_interval_s;
  }
  last_event_t_ = t;

  if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    ingest(*rfid);
  } else if (const auto* imu = std::get_if<io::ImuRecord>(&event)) {
    const std::size_t rejected_before = imu_.rejected();
    imu_.add(*imu);
    if (imu_.rejected() != rejected_before) {
      ++summary_.rejected["invalid_imu"];
    } else {
      standstill_.add(*imu);
      ++summary_.events_used;
    }
  } else if (const auto* wheel = std::get_if<io::WheelRecord>(&event);
             wheel != nullptr && options_.standstill.enabled && std::isfinite(wheel->speed)) {
    standstill_.add(*wheel);  // only to tell a standing car (T's car has no odometer)
    ++summary_.events_used;
  } else {
    // Compass (and wheel speed without the zero-velocity detector): valid input that T's
    // method does not use (a gyro/accelerometer only, T Table III), so ignored, not rejected
    // (RunSummary).
    ++summary_.ignored["not used by togashi"];
  }
}

void TogashiEstimator::finish(std::vector<Estimate>& out) {
  if (!started_) return;
  while (next_epoch_t_ <= last_event_t_) {
    run_epoch(next_epoch_t_, out);
    next_epoch_t_ += options_.estimation_interval_s;
  }
}

void TogashiEstimator::no_fix(TogashiEpoch& epoch, const std::string& reason) {
  epoch.fix = false;
  epoch.no_fix_reason = reason;
  ++summary_.epochs_without_fix;
  ++no_fix_reasons_[reason];
  epochs_.push_back(std::move(epoch));
}

void TogashiEstimator::run_epoch(double t, std::vector<Estimate>& out) {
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
    return;
  }
  if (stopped) {
    run_stopped_epoch(t, epoch, out);
    return;
  }
  if (tracking && imu_.covers(t - options_.reception_window_s, t)) {
    epoch.window_displacement_enu = motion_displacement(t - options_.reception_window_s, t, motion);
    epoch.has_window_displacement = true;
  }

  const FixSolution solution = solve_fix(t, window, tracking, motion, epoch);
  if (!solution.ok) {
    no_fix(epoch, solution.reason);
    return;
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
  emit(t, final_position, solution.yaw, velocity, tracking, covariance, tracking,
       solution.signals_used, tracking, solution.track_fix, epoch, out);
}

Eigen::Vector3d TogashiEstimator::velocity_at(double t, const Motion& motion) const {
  return motion.velocity_ref +
         togashi::detail::rotate_z(motion.yaw_offset, imu_.velocity_change_level(motion.t_ref, t));
}

void TogashiEstimator::run_stopped_epoch(double t, TogashiEpoch& epoch,
                                         std::vector<Estimate>& out) {
  epoch.stopped = true;
  // Only receptions since the stop began: they need no eq. (2) displacement (the car has not
  // moved), so up to the tags' transmit interval of them are used unmoved.
  const double window = std::min(options_.standstill.reception_window_s, t - standstill_.since());
  const Motion standing;
  FixSolution solution = solve_fix(t, window, false, standing, epoch);
  if (!solution.ok) {
    no_fix(epoch, solution.reason);
    return;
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
  emit(t, position, yaw, Eigen::Vector3d::Zero(), true, stop_covariance_sum_ / stop_weight_sum_,
       true, solution.signals_used, true, solution.track_fix, epoch, out);
}

void TogashiEstimator::emit(double t, const Eigen::Vector3d& position, double yaw,
                            const Eigen::Vector3d& velocity, bool has_velocity,
                            const Eigen::Matrix2d& covariance, bool has_covariance,
                            int signals_used, bool tracking, const TrackFix& track_fix,
                            TogashiEpoch& epoch, std::vector<Estimate>& out) {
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
  if (context_.road != nullptr) {
    const LaneRecognition lane = recognise_lane(*context_.road, position, options_.lane_sigma_m);
    estimate.lane = lane.lane;
    estimate.lane_prob = lane.lane >= 0 ? lane.probability : 0.0;
  }
  out.push_back(estimate);
  ++summary_.epochs;

  track_.push_back(track_fix);
  have_final_ = true;
  final_tracking_ = tracking;
  final_t_ = t;
  final_enu_ = position;
  final_covariance_ = estimate.covariance;
  epoch.fix = true;
  epoch.final_enu = position;
  epochs_.push_back(std::move(epoch));
}

std::unique_ptr<Estimator> make_togashi_estimator(const EstimatorContext& context,
                                                  const YAML::Node& config) {
  return std::make_unique<TogashiEstimator>(context, TogashiOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
