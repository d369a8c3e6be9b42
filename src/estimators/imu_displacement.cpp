#include "tagnav/estimators/imu_displacement.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators {
namespace {

Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

bool finite(const io::ImuRecord& sample) {
  return std::isfinite(sample.t) && sample.accel.allFinite() && sample.gyro.allFinite();
}

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}

}  // namespace

void ImuDisplacementOptions::validate() const {
  require(gravity_mps2 > 0.0 && std::isfinite(gravity_mps2), "gravity_mps2", "must be > 0 [m/s^2]");
  require(tilt_average_s >= 0.0 && tilt_average_s < 60.0, "tilt_average_s",
          "must be in [0, 60) [s]");
  require(history_s > 0.0 && std::isfinite(history_s), "history_s", "must be > 0 [s]");
  require(max_gap_s > 0.0 && std::isfinite(max_gap_s), "max_gap_s", "must be > 0 [s]");
  require(max_extrapolation_s >= 0.0 && std::isfinite(max_extrapolation_s), "max_extrapolation_s",
          "must be >= 0 [s]");
}

ImuDisplacement::ImuDisplacement(ImuDisplacementOptions options) : options_(options) {
  options_.validate();
}

void ImuDisplacement::start(const io::ImuRecord& first) {
  // Initial attitude of the body in L: level (yaw 0 by definition of L), or tilted so that the
  // mean specific force points up, as it does at constant velocity (gravity only).
  Eigen::Matrix3d R_body_to_level = Eigen::Matrix3d::Identity();
  if (options_.tilt_from_accelerometer) {
    Eigen::Vector3d mean_force = Eigen::Vector3d::Zero();
    for (const auto& sample : tilt_buffer_) mean_force += sample.accel;
    if (mean_force.norm() > 0.0) {
      const double roll = std::atan2(mean_force.y(), mean_force.z());
      const double pitch = std::atan2(-mean_force.x(), std::hypot(mean_force.y(), mean_force.z()));
      R_body_to_level = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                            .toRotationMatrix();
    }
  }
  State state;
  state.t = first.t;
  state.R_body_to_level = R_body_to_level;
  state.gyro = first.gyro;
  state.accel_level = R_body_to_level * first.accel - Eigen::Vector3d(0, 0, options_.gravity_mps2);
  samples_.push_back(state);
  started_ = true;
}

void ImuDisplacement::add(const io::ImuRecord& sample) {
  if (!finite(sample)) {
    ++rejected_;
    return;
  }
  if (!started_) {
    if (!tilt_buffer_.empty() && sample.t < tilt_buffer_.back().t) {
      ++rejected_;
      return;
    }
    tilt_buffer_.push_back(sample);
    if (sample.t - tilt_buffer_.front().t < options_.tilt_average_s) return;
    start(tilt_buffer_.front());  // reads the whole buffer for the tilt
    const std::deque<io::ImuRecord> buffered = std::move(tilt_buffer_);
    tilt_buffer_.clear();
    for (std::size_t k = 1; k < buffered.size(); ++k) add(buffered[k]);
    return;
  }
  const State& previous = samples_.back();
  if (sample.t < previous.t) {
    ++rejected_;
    return;
  }
  const double dt = sample.t - previous.t;
  State next;
  next.t = sample.t;
  next.gyro = sample.gyro;
  // Attitude: trapezoidal rate over the interval, exact for constant angular velocity.
  next.R_body_to_level =
      previous.R_body_to_level * rotation_exp(0.5 * (previous.gyro + sample.gyro) * dt);
  // Gravity removed: a = R f + g with g = (0, 0, -g0) in L.
  next.accel_level =
      next.R_body_to_level * sample.accel - Eigen::Vector3d(0, 0, options_.gravity_mps2);
  // Double integration, exact for acceleration linear in time between samples.
  next.velocity = previous.velocity + 0.5 * (previous.accel_level + next.accel_level) * dt;
  next.position = previous.position + previous.velocity * dt +
                  (2.0 * previous.accel_level + next.accel_level) * (dt * dt / 6.0);
  next.outages = previous.outages + (dt > options_.max_gap_s ? 1 : 0);
  samples_.push_back(next);
  while (samples_.size() > 2 && samples_.back().t - samples_[1].t > options_.history_s) {
    samples_.pop_front();
  }
}

std::size_t ImuDisplacement::interval_index(double t) const {
  TAGNAV_CHECK(!samples_.empty(), "IMU history is empty");
  const auto after =
      std::upper_bound(samples_.begin(), samples_.end(), t,
                       [](double time, const State& state) { return time < state.t; });
  if (after == samples_.begin()) return 0;
  return static_cast<std::size_t>(std::distance(samples_.begin(), after)) - 1;
}

bool ImuDisplacement::covers(double s, double t) const {
  if (samples_.empty() || !std::isfinite(s) || !std::isfinite(t)) return false;
  const double lo = std::min(s, t);
  const double hi = std::max(s, t);
  if (lo < samples_.front().t || hi > samples_.back().t + options_.max_extrapolation_s)
    return false;
  const std::size_t lo_index = interval_index(lo);
  const std::size_t hi_index = interval_index(hi);
  if (samples_[hi_index].outages != samples_[lo_index].outages) return false;
  // Both inside one interval that is itself an outage.
  if (lo_index + 1 < samples_.size() &&
      samples_[lo_index + 1].outages != samples_[lo_index].outages && hi > samples_[lo_index].t) {
    return false;
  }
  return true;
}

ImuDisplacement::Point ImuDisplacement::integrals_at(double t) const {
  const std::size_t k = interval_index(t);
  const State& state = samples_[k];
  const double tau = t - state.t;
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();
  if (k + 1 < samples_.size()) {
    const State& next = samples_[k + 1];
    const double dt = next.t - state.t;
    if (dt > 0.0) jerk = (next.accel_level - state.accel_level) / dt;
  }
  Point point;
  point.velocity = state.velocity + state.accel_level * tau + 0.5 * jerk * tau * tau;
  point.position = state.position + state.velocity * tau + 0.5 * state.accel_level * tau * tau +
                   jerk * (tau * tau * tau / 6.0);
  return point;
}

ImuDisplacement::LevelIntegrals ImuDisplacement::level_integrals(double t) const {
  TAGNAV_CHECK(covers(t, t), "IMU integrals queried outside the covered history");
  return integrals_at(t);
}

Eigen::Vector3d ImuDisplacement::acceleration_displacement_level(double s, double t,
                                                                 double t_ref) const {
  TAGNAV_CHECK(covers(std::min({s, t, t_ref}), std::max({s, t, t_ref})),
               "IMU displacement queried outside the covered history");
  const Point at_s = integrals_at(s);
  const Point at_t = integrals_at(t);
  const Point at_ref = integrals_at(t_ref);
  return at_t.position - at_s.position - at_ref.velocity * (t - s);
}

Eigen::Vector3d ImuDisplacement::velocity_change_level(double s, double t) const {
  TAGNAV_CHECK(covers(s, t), "IMU velocity change queried outside the covered history");
  return integrals_at(t).velocity - integrals_at(s).velocity;
}

double ImuDisplacement::yaw_level(double t) const {
  const std::size_t k = interval_index(t);
  const State& state = samples_[k];
  const Eigen::Matrix3d R = state.R_body_to_level * rotation_exp(state.gyro * (t - state.t));
  return math::wrap_angle(std::atan2(R(1, 0), R(0, 0)));
}

Eigen::Vector3d ImuDisplacement::displacement(double s, double t, const Eigen::Vector3d& v_ref_enu,
                                              double t_ref, double yaw_offset) const {
  TAGNAV_CHECK(covers(std::min({s, t, t_ref}), std::max({s, t, t_ref})),
               "IMU displacement queried outside the covered history");
  return displacement_from(integrals_at(s), integrals_at(t), integrals_at(t_ref), s, t, v_ref_enu,
                           yaw_offset);
}

Eigen::Vector3d ImuDisplacement::displacement_from(const LevelIntegrals& at_s,
                                                   const LevelIntegrals& at_t,
                                                   const LevelIntegrals& at_ref, double s, double t,
                                                   const Eigen::Vector3d& v_ref_enu,
                                                   double yaw_offset) {
  // P_a(t) - P_a(s) - V_a(t_ref) (t - s), rotated from L to ENU by the yaw offset.
  const Eigen::Vector3d level = at_t.position - at_s.position - at_ref.velocity * (t - s);
  const double c = std::cos(yaw_offset);
  const double sn = std::sin(yaw_offset);
  const Eigen::Vector3d rotated(c * level.x() - sn * level.y(), sn * level.x() + c * level.y(),
                                level.z());
  return v_ref_enu * (t - s) + rotated;
}

}  // namespace tagnav::estimators
