#pragma once
// A synthetic tunnel drive for the Song-method tests, built here rather than with the
// simulator so that the truth, the tag layout and every noise term are explicit:
// the vehicle starts at the origin with heading `yaw0`, speed v(t) = v0 + a t and a slowly
// varying yaw rate; tags stand on both walls (±half_width from the true path) every
// `tag_spacing` metres of arc length, at the vehicle's height; RFID reports every tag within
// `rfid_range` once per second (all at the same timestamp unless `rfid_phase_spread`),
// with RSSI = r1 − 20 log10(d + noise) (the estimators' default log-distance law, n = 2);
// IMU and wheel at 100 Hz, compass at 10 Hz, with Song's noise levels (S §6).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/records.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators::testing {

struct DriveOptions {
  double duration_s = 40.0;
  double v0_mps = 8.0;
  double accel_mps2 = 0.1;
  double yaw0_rad = 0.3;
  double yaw_rate_amplitude_radps = 0.02;  // ω(t) = A sin(2π t / 20 s)
  double tag_spacing_m = 6.0;              // S §4.1
  double half_width_m = 3.0;               // 6 m wide tunnel (S §6.2)
  double rfid_range_m = 7.0;
  double r1 = -70.0;
  double range_sigma_m = 0.3;
  double accel_sigma_mps2 = 0.1;                             // S §6
  double gyro_sigma_radps = 0.2 * std::numbers::pi / 180.0;  // S §6
  double wheel_sigma_mps = 0.05;
  double compass_sigma_rad = 0.02;
  bool rfid_phase_spread = false;  // true: each tag reports at its own phase within the second
  double rfid_outage_begin_s = -1.0, rfid_outage_end_s = -1.0;  // no RFID in [begin, end)
  double imu_outage_begin_s = -1.0, imu_outage_end_s = -1.0;    // no IMU in [begin, end)
  // A stop: the speed (and yaw rate) scaled down linearly over stop_ramp_s to 0 at
  // stop_begin_s, 0 for stop_duration_s (the wheel then reads exactly 0, as an odometer
  // without pulses does), back up over stop_ramp_s. stop_begin_s < 0: no stop.
  double stop_begin_s = -1.0, stop_duration_s = 20.0, stop_ramp_s = 4.0;
  unsigned seed = 1;
};

struct TruthSample {
  double t;
  Eigen::Vector2d p;
  Eigen::Vector2d v;
  double yaw;
  double speed;
};

struct Drive {
  std::vector<TruthSample> truth;  // every 10 ms
  site::TagDatabase tags;
  io::DatasetMeta meta;
  std::vector<io::Event> events;  // time-ordered; at equal times IMU, RFID, wheel, compass
  [[nodiscard]] EstimatorContext context() const {
    EstimatorContext c;
    c.meta = &meta;
    c.tags = &tags;
    return c;
  }
  // Truth at time t (linear interpolation between 10 ms samples).
  [[nodiscard]] TruthSample at(double t) const {
    const double k = std::clamp(t * 100.0, 0.0, static_cast<double>(truth.size() - 1));
    const auto i = static_cast<std::size_t>(std::floor(k));
    const std::size_t j = std::min(i + 1, truth.size() - 1);
    const double f = k - static_cast<double>(i);
    TruthSample s = truth[i];
    s.t = t;
    s.p = (1 - f) * truth[i].p + f * truth[j].p;
    s.v = (1 - f) * truth[i].v + f * truth[j].v;
    s.yaw = truth[i].yaw + f * math::angle_difference(truth[j].yaw, truth[i].yaw);
    return s;
  }
};

// The factor of the stop on v0 + a t and on the yaw rate, in [0, 1] (1 without a stop).
inline double stop_factor(const DriveOptions& o, double t) {
  if (o.stop_begin_s < 0.0) return 1.0;
  const double end = o.stop_begin_s + o.stop_duration_s;
  if (t <= o.stop_begin_s - o.stop_ramp_s || t >= end + o.stop_ramp_s) return 1.0;
  if (t < o.stop_begin_s) return (o.stop_begin_s - t) / o.stop_ramp_s;
  if (t > end) return (t - end) / o.stop_ramp_s;
  return 0.0;
}

inline double speed_at(const DriveOptions& o, double t) {
  const double base = o.v0_mps + o.accel_mps2 * t;
  return o.stop_begin_s < 0.0 ? base : base * stop_factor(o, t);
}

// Longitudinal acceleration (o.accel_mps2 exactly without a stop; else dv/dt by central
// differences over 1 ms).
inline double accel_at(const DriveOptions& o, double t) {
  if (o.stop_begin_s < 0.0) return o.accel_mps2;
  return (speed_at(o, t + 5e-4) - speed_at(o, t - 5e-4)) / 1e-3;
}

inline double yaw_rate(const DriveOptions& o, double t) {
  const double rate = o.yaw_rate_amplitude_radps * std::sin(2.0 * std::numbers::pi * t / 20.0);
  return o.stop_begin_s < 0.0 ? rate : rate * stop_factor(o, t);
}

inline Drive make_drive(const DriveOptions& o) {
  Drive drive;
  drive.meta.antennas = {Eigen::Vector3d::Zero()};  // S: one reader at the vehicle centre
  // Truth by fine integration (1 ms midpoint steps), sampled every 10 ms.
  const int samples = static_cast<int>(std::round(o.duration_s * 100.0));
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double yaw = o.yaw0_rad;
  double arc = 0.0;
  std::vector<std::pair<double, Eigen::Vector2d>> path;  // (arc length, point)
  std::vector<double> path_yaw;
  for (int k = 0; k <= samples; ++k) {
    const double t = k / 100.0;
    const double speed = speed_at(o, t);
    drive.truth.push_back(
        {t, p, speed * Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), yaw, speed});
    path.emplace_back(arc, p);
    path_yaw.push_back(yaw);
    for (int m = 0; m < 10; ++m) {
      const double tm = t + (m + 0.5) * 1e-3;
      const double vm = speed_at(o, tm);
      const double yaw_mid = yaw + 0.5e-3 * yaw_rate(o, tm);
      p += 1e-3 * vm * Eigen::Vector2d(std::cos(yaw_mid), std::sin(yaw_mid));
      arc += 1e-3 * vm;
      yaw += 1e-3 * yaw_rate(o, tm);
    }
  }
  // Tags on both walls every tag_spacing_m of arc length, from 6 m behind the start.
  std::vector<site::Tag> tags;
  io::TagId id = 100;
  for (double s = 0.0; s <= arc + 10.0; s += o.tag_spacing_m) {
    const auto it = std::lower_bound(path.begin(), path.end(), s,
                                     [](const auto& a, double value) { return a.first < value; });
    const std::size_t i =
        std::min<std::size_t>(static_cast<std::size_t>(it - path.begin()), path.size() - 1);
    const Eigen::Vector2d normal(-std::sin(path_yaw[i]), std::cos(path_yaw[i]));
    for (double side : {1.0, -1.0}) {
      site::Tag tag;
      tag.id = id++;
      const Eigen::Vector2d q = path[i].second + side * o.half_width_m * normal;
      tag.position_enu = Eigen::Vector3d(q.x(), q.y(), 0.0);
      tags.push_back(tag);
    }
  }
  drive.tags = site::TagDatabase(tags);

  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<double> phase(tags.size(), 0.0);
  if (o.rfid_phase_spread) {
    for (auto& ph : phase) ph = std::round(uniform(rng) * 99.0) / 100.0;
  }
  for (int k = 0; k <= samples; ++k) {
    const double t = k / 100.0;
    const TruthSample& s = drive.truth[static_cast<std::size_t>(k)];
    if (!(t >= o.imu_outage_begin_s && t < o.imu_outage_end_s)) {
      io::ImuRecord imu;
      imu.t = t;
      imu.accel = Eigen::Vector3d(accel_at(o, t) + o.accel_sigma_mps2 * gauss(rng),
                                  s.speed * yaw_rate(o, t) + o.accel_sigma_mps2 * gauss(rng), 9.81);
      imu.gyro = Eigen::Vector3d(0.0, 0.0, yaw_rate(o, t) + o.gyro_sigma_radps * gauss(rng));
      drive.events.emplace_back(imu);
    }
    if (!(t >= o.rfid_outage_begin_s && t < o.rfid_outage_end_s)) {
      for (std::size_t i = 0; i < tags.size(); ++i) {
        const int phase_k = static_cast<int>(std::round(phase[i] * 100.0));
        if ((k - phase_k) % 100 != 0 || k < phase_k) continue;
        const double d = (tags[i].position_enu.head<2>() - s.p).norm();
        if (d > o.rfid_range_m) continue;
        const double noisy = std::max(0.1, d + o.range_sigma_m * gauss(rng));
        drive.events.emplace_back(
            io::RfidRecord{t, 0, tags[i].id, o.r1 - 20.0 * std::log10(noisy)});
      }
    }
    const double wheel_noise = o.wheel_sigma_mps * gauss(rng);
    const bool standing = o.stop_begin_s >= 0.0 && s.speed == 0.0;
    drive.events.emplace_back(io::WheelRecord{t, standing ? 0.0 : s.speed + wheel_noise});
    if (k % 10 == 0) {
      drive.events.emplace_back(
          io::CompassRecord{t, math::wrap_angle(s.yaw + o.compass_sigma_rad * gauss(rng))});
    }
  }
  return drive;
}

struct RunOutput {
  std::vector<Estimate> estimates;
  RunSummary summary;
};

inline RunOutput run(Estimator& estimator, const std::vector<io::Event>& events) {
  RunOutput output;
  for (const auto& event : events) estimator.process(event, output.estimates);
  estimator.finish(output.estimates);
  output.summary = estimator.summary();
  return output;
}

// Horizontal position errors of the estimates with t in [t_begin, t_end].
inline std::vector<double> position_errors(const Drive& drive,
                                           const std::vector<Estimate>& estimates,
                                           double t_begin = 0.0, double t_end = 1e9) {
  std::vector<double> errors;
  for (const auto& e : estimates) {
    if (e.t < t_begin || e.t > t_end) continue;
    errors.push_back((e.position.head<2>() - drive.at(e.t).p).norm());
  }
  return errors;
}

inline double rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return values.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(values.size()));
}

}  // namespace tagnav::estimators::testing
