#include "tagnav/estimators/song_driver.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "tagnav/estimators/song_multilateration.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::song {
namespace {

// Recent ranges older than this are dropped from the auto-init / multilateration buffer.
constexpr double kRecentHorizonS = 10.0;
// Below this GNSS speed [m/s] the course over ground is noise, not a heading.
constexpr double kMinCourseSpeedMps = 1.0;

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
