#include "tagnav/estimators/song_driver.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "tagnav/estimators/song_multilateration.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::song {
namespace {

// Recent ranges older than this are dropped from the auto-init / multilateration buffer.
constexpr double kRecentHorizonS = 10.0;
// Below this GNSS speed [m/s] the course over ground is noise, not a heading.
constexpr double kMinCourseSpeedMps = 1.0;
// The stop state is re-evaluated at most this often [s] (the detector scans its window): a
// start is then seen within 0.1 s, 0.01-0.03 m of travel at 1-3 m/s^2.
constexpr double kStandstillCheckS = 0.1;
// The speed bound of a still-IMU stop is the filter's speed + this many 1σ of it (~98 %
// one-sided for a Gaussian speed).
constexpr double kStandstillSpeedSigmas = 2.0;
// Accelerometer 1σ for the detector when neither the options nor the dataset state it
// [m/s^2] (S §6), and g [m/s^2].
constexpr double kDefaultAccelSigmaMps2 = 0.1;
constexpr double kGravityMps2 = 9.80665;

}  // namespace

SongDriver::SongDriver(const EstimatorContext& context, const CommonOptions& common)
    : EventPipeline(context, (common.validate(), common.pipeline())),
      common_(common),
      converter_(context, common.ranging) {}

void SongDriver::remember(double t, int antenna, const RangeObservation& range) {
  recent_.push_back({t, antenna, range});
  if (recent_.size() > 64 && recent_.front().t < t - kRecentHorizonS) {
    recent_.erase(std::remove_if(recent_.begin(), recent_.end(),
                                 [&](const RecentRange& r) { return r.t < t - kRecentHorizonS; }),
                  recent_.end());
  }
}

void SongDriver::on_group(const EventGroup& in) {
  Group group;
  group.t = in.t;
  group.wheel_speed_mps = in.wheel_speed_mps;
  group.compass_yaw_rad = in.compass_yaw_rad;
  group.gnss = in.gnss;
  if (in.gnss) gnss_ = in.gnss;
  ranges_seen_ += in.rfid.size() + in.ranges.size();
  // Whether this instant has a valid measurement (a range that converts, even one the method
  // ignores now): then the method sees the group and predicts to its time, as it always did.
  bool valid_range = false;
  const char* ignored = ranges_ignored();
  const auto take = [&](const auto& readings, const auto& convert) {
    for (const auto& reading : readings) {
      const char* rejection = nullptr;
      if (auto range = convert(reading, rejection)) {
        valid_range = true;
        if (ignored) continue;
        remember(in.t, reading.record.antenna, *range);
        group.ranges.push_back(*range);
      } else if (!ignored) {
        reject(rejection);
      }
    }
  };
  take(in.rfid, [&](const TagReading& reading, const char*& rejection) {
    return converter_.from_rssi(reading, rejection);
  });
  take(in.ranges, [&](const RadioRangeReading& reading, const char*& rejection) {
    return converter_.from_radio(reading, rejection);
  });
  if (ignored) ignore(ignored, in.rfid.size() + in.ranges.size());
  if (group.events() == 0 && !valid_range) return;  // every reading refused: no group
  on_measurements(group);
}

std::vector<RangeObservation> SongDriver::recent_ranges(double t, double window_s) const {
  std::vector<RangeObservation> ranges;
  std::vector<std::pair<io::TagId, int>> seen;
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it) {
    if (it->t > t) continue;
    if (it->t <= t - window_s) break;
    const std::pair<io::TagId, int> key{it->range.tag_id, it->antenna};
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
    seen.push_back(key);
    ranges.push_back(it->range);
  }
  return ranges;
}

std::optional<std::pair<State, StateMatrix>> SongDriver::initial_state(double t) const {
  const InitialState& init = common_.initial;
  State x = State::Zero();
  StateMatrix P = StateMatrix::Zero();
  const bool gnss_start = !init.position && init.start != StartSource::kRanges && gnss_ &&
                          gnss_->t <= t && t - gnss_->t < init.init_window_s;
  std::optional<double> course;
  if (gnss_start && gnss_->course_rad && gnss_->speed_mps &&
      *gnss_->speed_mps >= kMinCourseSpeedMps) {
    course = *gnss_->course_rad;
  }
  const std::optional<double> yaw = init.yaw ? init.yaw : course ? course : latest_compass();
  x(kYaw) = math::wrap_angle(yaw.value_or(0.0));
  // Unknown heading: a standard deviation of pi/sqrt(3) is that of a uniform angle.
  const double sigma_yaw = yaw ? init.sigma_yaw_rad : std::numbers::pi / std::sqrt(3.0);
  if (init.position) {
    x.head<2>() = *init.position;
    P(kPe, kPe) = P(kPn, kPn) = init.sigma_position_m * init.sigma_position_m;
    x.segment<2>(kVe) = init.velocity;
  } else if (gnss_start) {
    // The GNSS fix: position with its own σ, velocity from speed and course when given.
    x.head<2>() = gnss_->position.head<2>();
    const double sigma = gnss_->sigma_h_m > 0.0 ? gnss_->sigma_h_m : common_.gnss_sigma_m;
    P(kPe, kPe) = P(kPn, kPn) = sigma * sigma;
    const std::optional<double> speed = gnss_->speed_mps ? gnss_->speed_mps : latest_wheel();
    if (speed) {
      x(kVe) = *speed * std::cos(x(kYaw));
      x(kVn) = *speed * std::sin(x(kYaw));
    } else {
      x.segment<2>(kVe) = init.velocity;
    }
  } else {
    if (init.start == StartSource::kGnss) return std::nullopt;  // waits for a fix
    const MultilaterationResult fix =
        multilaterate(recent_ranges(t, init.init_window_s), common_.geometry, x(kYaw), {});
    if (!fix.ok) return std::nullopt;
    x.head<2>() = fix.position;
    P.block<2, 2>(kPe, kPe) = fix.covariance;
    if (latest_wheel()) {
      x(kVe) = *latest_wheel() * std::cos(x(kYaw));
      x(kVn) = *latest_wheel() * std::sin(x(kYaw));
    } else {
      x.segment<2>(kVe) = init.velocity;
    }
  }
  P(kVe, kVe) = P(kVn, kVn) = init.sigma_velocity_mps * init.sigma_velocity_mps;
  P(kYaw, kYaw) = sigma_yaw * sigma_yaw;
  return std::make_pair(x, P);
}

MotionInput SongDriver::input_at(double t) const {
  if (imu_ && t - imu_->t <= common_.imu_timeout_s) {
    return MotionInput(imu_->accel.x(), imu_->accel.y(), imu_->gyro.z());
  }
  if (odometry_ && t - odometry_->t <= common_.imu_timeout_s) {
    // No accelerometer: a car that does not slide turns its velocity with its heading, so the
    // lateral specific force is the centripetal v ωz; the longitudinal one is taken as 0 (the
    // speed follows from the odometry speed updates).
    const double yaw_rate = odometry_->yaw_rate_rad_s;
    return MotionInput(0.0, odometry_->speed_mps * yaw_rate, yaw_rate);
  }
  return MotionInput::Zero();
}

double SongDriver::input_expires(double t) const {
  if (imu_ && t - imu_->t <= common_.imu_timeout_s) return imu_->t + common_.imu_timeout_s;
  if (odometry_ && t - odometry_->t <= common_.imu_timeout_s) {
    return odometry_->t + common_.imu_timeout_s;
  }
  return t;
}

std::string SongDriver::not_started_reason() const {
  if (started()) return {};
  const InitialState& init = common_.initial;
  std::string lacked = "no initial: {position: [x, y]} in --config";
  if (init.start != StartSource::kRanges) lacked += ", no GNSS fix (gnss.csv)";
  if (init.start != StartSource::kGnss) {
    lacked += ranges_seen_ == 0 ? ", no tag readings or ranges"
                                : ", and no multilateration fix (ranges to >= 3 non-collinear "
                                  "tags within initial.init_window_s)";
  }
  if (init.time_s) lacked += " at or after initial.time_s";
  return name() + " never started: " + lacked;
}

FilterDriver::FilterDriver(const EstimatorContext& context, const CommonOptions& common,
                           const Sensors& sensors)
    : SongDriver(context, common), sensors_(sensors) {
  // Without ranges as updates they are still needed for the start unless it is given or
  // comes from GNSS (a multilateration fix).
  const InitialState& initial = common.initial;
  if (sensors_.use.use_ranges || (!initial.position && initial.start != StartSource::kGnss)) {
    require_range_conversion(!sensors_.use.use_ranges);
  }
  sensors_.standstill.validate();
  if (sensors_.standstill.detector.enabled) {
    double accel_sigma = sensors_.standstill.detector.accel_sigma_mps2;
    if (!(accel_sigma > 0.0)) {
      accel_sigma = context.meta != nullptr && context.meta->imu.noise_sigma > 0.0
                        ? context.meta->imu.noise_sigma
                        : kDefaultAccelSigmaMps2;
    }
    standstill_.emplace(sensors_.standstill.detector, accel_sigma, kGravityMps2);
  }
}

void FilterDriver::watch_wheel(double t, double speed_mps) {
  if (standstill_ && sensors_.use.use_wheel) standstill_->add(io::WheelRecord{t, speed_mps});
}

void FilterDriver::hold_if_stopped(double t) {
  if (!standstill_ || !started()) return;
  if (t >= next_check_t_) {
    // A still IMU is also a car at constant velocity: the speed that may make it a stop is
    // the filter's speed plus kStandstillSpeedSigmas of its uncertainty, so a filter that
    // has not yet learnt its speed (a start at v = 0 with sigma_velocity_mps) does not hold.
    const State x = state_now();
    const StateMatrix P = covariance_now();
    const double speed_sigma = std::sqrt(std::max(0.0, P(kVe, kVe) + P(kVn, kVn)));
    const bool was_stopped = stopped_;
    stopped_ = standstill_->update(t, true,
                                   x.segment<2>(kVe).norm() + kStandstillSpeedSigmas * speed_sigma);
    if (stopped_ && !was_stopped) stop_position_covariance_ = P.block<2, 2>(kPe, kPe);
    next_check_t_ = t + kStandstillCheckS;
  }
  if (!stopped_) return;
  // A standing car: no velocity along ψ (the wheel row at 0) and none across it.
  FusionMeasurement zero;
  zero.has_wheel = true;
  zero.wheel_speed_mps = 0.0;
  zero.wheel_sigma_mps = sensors_.standstill.sigma_mps;
  zero.has_nonholonomic = true;
  zero.nonholonomic_sigma_mps = sensors_.standstill.sigma_mps;
  update_zero_velocity(zero);
  // The held filter is no more certain of where it stands than when it stopped: the
  // zero-velocity rows pin the velocity, and the standing links' repeated readings (one
  // shadowing draw) would otherwise shrink the position sigma (6.7 -> 0.8 m on
  // default_stop_and_go) and keep the error it stopped with through and after the stop.
  if (sensors_.standstill.keep_position_covariance) {
    keep_position_covariance(stop_position_covariance_);
  }
}

std::optional<StateMatrix> position_covariance_at_least(const StateMatrix& P,
                                                        const Eigen::Matrix2d& floor) {
  const Eigen::Matrix2d position = P.block<2, 2>(kPe, kPe);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(floor - position);
  const Eigen::Vector2d missing = eigen.eigenvalues().cwiseMax(0.0);
  if (!(missing.maxCoeff() > 0.0)) return std::nullopt;
  StateMatrix raised = P;
  raised.block<2, 2>(kPe, kPe) +=
      eigen.eigenvectors() * missing.asDiagonal() * eigen.eigenvectors().transpose();
  return raised;
}

const char* FilterDriver::ranges_ignored() const {
  if (sensors_.use.use_ranges) return nullptr;
  const InitialState& initial = common().initial;
  if (!started() && !initial.position && initial.start != StartSource::kGnss) {
    return nullptr;  // the start needs them
  }
  // dr by design, the others with use_ranges: false by configuration.
  return sensors_.dead_reckoning ? reasons::kRangesNotUsedByDr : reasons::kRangesOff;
}

bool FilterDriver::started_at(double t) {
  // A configured initial state starts the filter at the first event; an automatic one waits
  // for a GNSS or multilateration fix (on_measurements).
  return started() || (common().initial.position && initialise(t));
}

FusionMeasurement FilterDriver::wheel_row(double speed_mps) const {
  FusionMeasurement wheel;
  wheel.wheel_sigma_mps = sensors_.wheel_sigma_mps;
  wheel.has_wheel = true;
  wheel.wheel_speed_mps = speed_mps;
  wheel.has_nonholonomic = sensors_.nonholonomic_sigma_mps > 0.0;  // not in S
  wheel.nonholonomic_sigma_mps = sensors_.nonholonomic_sigma_mps;
  return wheel;
}

FusionMeasurement FilterDriver::vehicle_rows(const FusionMeasurement& rows) {
  FusionMeasurement vehicle;
  vehicle.geometry = rows.geometry;
  vehicle.has_wheel = rows.has_wheel;
  vehicle.wheel_speed_mps = rows.wheel_speed_mps;
  vehicle.wheel_sigma_mps = rows.wheel_sigma_mps;
  vehicle.has_nonholonomic = rows.has_nonholonomic;
  vehicle.nonholonomic_sigma_mps = rows.nonholonomic_sigma_mps;
  vehicle.has_compass = rows.has_compass;
  vehicle.compass_yaw_rad = rows.compass_yaw_rad;
  vehicle.compass_sigma_rad = rows.compass_sigma_rad;
  return vehicle;
}

void FilterDriver::on_imu(const io::ImuRecord& imu) {
  if (!sensors_.use.use_imu) {
    ignore(reasons::kImuOff);
    return;
  }
  if (standstill_) standstill_->add(imu);
  if (!started_at(imu.t)) {
    ignore(reasons::kBeforeInitialisation);
  } else {
    predict_to(imu.t);  // with the previous input (zero-order hold)
    accept();
  }
  hold_input(imu);
  hold_if_stopped(imu.t);
}

void FilterDriver::on_odometry(const io::OdometryRecord& odometry) {
  // Odometry without an accelerometer: its yaw rate drives the heading (input_at), its
  // speed is a wheel measurement at its own time.
  watch_wheel(odometry.t, odometry.speed_mps);
  if (!started_at(odometry.t)) {
    ignore(reasons::kBeforeInitialisation);
    hold_input(odometry);
    return;
  }
  predict_to(odometry.t);
  hold_input(odometry);
  if (sensors_.use.use_wheel) {
    update_vehicle(wheel_row(odometry.speed_mps));
  } else {
    accept();  // the yaw rate alone
  }
  hold_if_stopped(odometry.t);
}

void FilterDriver::on_measurements(const Group& group) {
  if (group.wheel_speed_mps) watch_wheel(group.t, *group.wheel_speed_mps);
  if (!started()) {
    if (!initialise(group.t)) {
      ignore(reasons::kBeforeInitialisation, group.events());
      return;
    }
    if (!common().initial.position) {
      accept(group.events());  // these ranges / this fix made the start; not reused
      return;
    }
  }
  predict_to(group.t);
  FusionMeasurement rows;  // S eq. (17): one stacked update per timestamp
  rows.geometry = common().geometry;
  rows.wheel_sigma_mps = sensors_.wheel_sigma_mps;
  rows.compass_sigma_rad = sensors_.compass_sigma_rad;
  if (stopped_ && sensors_.standstill.hold_ranges && sensors_.use.use_ranges) {
    ignore(reasons::kRangesWhileStopped, group.ranges.size());
  } else if (sensors_.use.use_ranges) {
    rows.ranges = group.ranges;
  } else {
    ignore(sensors_.dead_reckoning ? reasons::kRangesNotUsedByDr : reasons::kRangesOff,
           group.ranges.size());
  }
  if (group.wheel_speed_mps) {
    if (sensors_.use.use_wheel) {
      rows.has_wheel = true;
      rows.wheel_speed_mps = *group.wheel_speed_mps;
      rows.has_nonholonomic = sensors_.nonholonomic_sigma_mps > 0.0;  // not in S
      rows.nonholonomic_sigma_mps = sensors_.nonholonomic_sigma_mps;
    } else {
      ignore(reasons::kWheelOff);
    }
  }
  if (group.compass_yaw_rad) {
    if (sensors_.use.use_compass) {
      rows.has_compass = true;
      rows.compass_yaw_rad = *group.compass_yaw_rad;
    } else {
      ignore(reasons::kCompassOff);
    }
  }
  const io::GnssRecord* gnss = nullptr;
  if (group.gnss) {
    if (sensors_.dead_reckoning) {
      ignore(reasons::kGnssNotUsedByDr);  // dead reckoning: GNSS only for the start
    } else if (!sensors_.use.use_gnss) {
      ignore(reasons::kGnssOff);
    } else {
      gnss = &*group.gnss;
    }
  }
  update_group(rows, gnss);
  hold_if_stopped(group.t);
}

Estimate make_estimate(double t, const State& x, const StateMatrix& P, double vehicle_height_m,
                       int signals_used) {
  Estimate estimate;
  estimate.t = t;
  estimate.position = Eigen::Vector3d(x(kPe), x(kPn), vehicle_height_m);
  estimate.has_velocity = true;
  estimate.velocity = x.segment<2>(kVe);
  estimate.has_yaw = true;
  estimate.yaw = x(kYaw);
  estimate.has_covariance = true;
  estimate.covariance = P.block<2, 2>(kPe, kPe);
  estimate.signals_used = signals_used;
  return estimate;
}

}  // namespace tagnav::estimators::song
