#include "tagnav/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/sim/random.hpp"

namespace tagnav::sim {
namespace {

void require(bool ok, const std::string& field, const char* message) {
  if (!ok) throw Error("", 0, field, message);
}
bool finite_nonnegative(double x) { return std::isfinite(x) && x >= 0.0; }
bool valid_rate(double rate_hz) { return rate_hz > 0.0 && rate_hz <= 10000.0; }

}  // namespace

void ImuOptions::validate() const {
  require(valid_rate(rate_hz), "rate_hz", "expected a rate in (0, 10000] Hz");
  require(finite_nonnegative(accel_noise_mps2), "accel_noise_mps2", "expected a 1-sigma >= 0");
  require(finite_nonnegative(gyro_noise_radps), "gyro_noise_radps", "expected a 1-sigma >= 0");
  require(finite_nonnegative(accel_bias_mps2), "accel_bias_mps2", "expected a 1-sigma >= 0");
  require(finite_nonnegative(accel_bias_walk_mps2_per_sqrt_s), "accel_bias_walk_mps2_per_sqrt_s",
          "expected a density >= 0");
  require(finite_nonnegative(gyro_bias_radps), "gyro_bias_radps", "expected a 1-sigma >= 0");
  require(finite_nonnegative(gyro_bias_walk_radps_per_sqrt_s), "gyro_bias_walk_radps_per_sqrt_s",
          "expected a density >= 0");
  for (const Outage& outage : outages) {
    require(std::isfinite(outage.start_s) && outage.start_s >= 0.0 &&
                std::isfinite(outage.duration_s) && outage.duration_s > 0.0,
            "outages", "expected start_s >= 0 and duration_s > 0");
  }
}

void WheelOptions::validate() const {
  require(valid_rate(rate_hz), "rate_hz", "expected a rate in (0, 10000] Hz");
  require(finite_nonnegative(noise_mps), "noise_mps", "expected a 1-sigma >= 0");
  require(std::isfinite(scale_factor_error) && std::abs(scale_factor_error) < 0.5,
          "scale_factor_error", "expected a fraction in (-0.5, 0.5)");
  require(finite_nonnegative(scale_factor_sigma) && scale_factor_sigma < 0.2, "scale_factor_sigma",
          "expected a 1-sigma fraction in [0, 0.2)");
}

void CompassOptions::validate() const {
  require(valid_rate(rate_hz), "rate_hz", "expected a rate in (0, 10000] Hz");
  require(finite_nonnegative(noise_rad), "noise_rad", "expected a 1-sigma >= 0");
  require(std::isfinite(bias_rad) && std::abs(bias_rad) < 3.2, "bias_rad", "expected |bias| < pi");
  require(finite_nonnegative(bias_sigma_rad), "bias_sigma_rad", "expected a 1-sigma >= 0");
  require(finite_nonnegative(disturbance_sigma_rad), "disturbance_sigma_rad",
          "expected a 1-sigma >= 0");
  require(disturbance_decorrelation_m > 0.0, "disturbance_decorrelation_m",
          "expected a positive distance");
}

void RangesOptions::validate() const {
  require(valid_rate(rate_hz), "rate_hz", "expected a rate in (0, 10000] Hz");
  require(antenna >= 0, "antenna", "expected an antenna index >= 0");
  require(finite_nonnegative(noise_m), "noise_m", "expected a 1-sigma >= 0");
  require(std::isfinite(max_range_m) && max_range_m > 0.0, "max_range_m", "expected a range > 0 m");
  require(
      std::isfinite(dropout_probability) && dropout_probability >= 0.0 && dropout_probability < 1.0,
      "dropout_probability", "expected a probability in [0, 1)");
  require(std::isfinite(nlos_probability) && nlos_probability >= 0.0 && nlos_probability <= 1.0,
          "nlos_probability", "expected a probability in [0, 1]");
  require(std::isfinite(nlos_bias_mean_m) && nlos_bias_mean_m > 0.0, "nlos_bias_mean_m",
          "expected a mean excess > 0 m");
  for (const Outage& outage : outages) {
    require(std::isfinite(outage.start_s) && outage.start_s >= 0.0 &&
                std::isfinite(outage.duration_s) && outage.duration_s > 0.0,
            "outages", "expected start_s >= 0 and duration_s > 0");
  }
}

void GnssOptions::validate() const {
  require(valid_rate(rate_hz), "rate_hz", "expected a rate in (0, 10000] Hz");
  require(finite_nonnegative(noise_h_m), "noise_h_m", "expected a 1-sigma >= 0");
  require(finite_nonnegative(noise_v_m), "noise_v_m", "expected a 1-sigma >= 0");
  require(finite_nonnegative(correlation_time_s), "correlation_time_s",
          "expected a time constant >= 0 s (0 = white)");
  require(std::isfinite(min_reported_sigma_m) && min_reported_sigma_m > 0.0, "min_reported_sigma_m",
          "expected a sigma > 0 m");
  require(finite_nonnegative(speed_noise_mps), "speed_noise_mps", "expected a 1-sigma >= 0");
  require(finite_nonnegative(course_noise_rad), "course_noise_rad", "expected a 1-sigma >= 0");
  require(finite_nonnegative(course_min_speed_mps), "course_min_speed_mps",
          "expected a speed >= 0");
  for (const CoveredSection& section : covered) {
    require(std::isfinite(section.start_station_m) && section.start_station_m >= 0.0 &&
                std::isfinite(section.end_station_m) &&
                section.end_station_m > section.start_station_m,
            "covered", "expected 0 <= start_station_m < end_station_m");
  }
  for (const Outage& outage : outages) {
    require(std::isfinite(outage.start_s) && outage.start_s >= 0.0 &&
                std::isfinite(outage.duration_s) && outage.duration_s > 0.0,
            "outages", "expected start_s >= 0 and duration_s > 0");
  }
}

void OdometryOptions::validate() const {
  require(valid_rate(rate_hz), "rate_hz", "expected a rate in (0, 10000] Hz");
  require(finite_nonnegative(speed_noise_mps), "speed_noise_mps", "expected a 1-sigma >= 0");
  require(std::isfinite(speed_scale_factor_error) && std::abs(speed_scale_factor_error) < 0.5,
          "speed_scale_factor_error", "expected a fraction in (-0.5, 0.5)");
  require(finite_nonnegative(yaw_rate_noise_radps), "yaw_rate_noise_radps",
          "expected a 1-sigma >= 0");
  require(std::isfinite(yaw_rate_bias_radps) && std::abs(yaw_rate_bias_radps) < 1.0,
          "yaw_rate_bias_radps", "expected |bias| < 1 rad/s");
}

void SensorOptions::validate() const {
  auto prefixed = [](const char* prefix, auto&& check) {
    try {
      check();
    } catch (const Error& e) {
      throw Error("", 0, std::string(prefix) + e.where().field, e.issues().front().message);
    }
  };
  prefixed("imu.", [&] { imu.validate(); });
  prefixed("wheel.", [&] { wheel.validate(); });
  prefixed("compass.", [&] { compass.validate(); });
  prefixed("ranges.", [&] { ranges.validate(); });
  prefixed("gnss.", [&] { gnss.validate(); });
  prefixed("odometry.", [&] { odometry.validate(); });
}

std::vector<double> sample_times(double rate_hz, double duration_s) {
  std::vector<double> times;
  const auto count = static_cast<std::size_t>(std::floor(duration_s * rate_hz + 1e-9)) + 1;
  times.reserve(count);
  for (std::size_t k = 0; k < count; ++k) times.push_back(static_cast<double>(k) / rate_hz);
  return times;
}

std::vector<io::ImuRecord> simulate_imu(const Trajectory& trajectory, const ImuOptions& options,
                                        std::uint64_t seed) {
  std::vector<io::ImuRecord> records;
  if (!options.present) return records;
  const RandomStream noise(seed, Stream::kImu);
  const double dt = 1.0 / options.rate_hz;
  // Bias: turn-on value, then a random walk b_k = b_{k-1} + q sqrt(dt) e_k.
  Eigen::Vector3d accel_bias, gyro_bias;
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::uint64_t>(axis);
    accel_bias[axis] = options.accel_bias_mps2 * noise.normal(0xB1A5, a, 0);
    gyro_bias[axis] = options.gyro_bias_radps * noise.normal(0xB1A5, a, 1);
  }
  const auto times = sample_times(options.rate_hz, trajectory.duration_s());
  records.reserve(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const TruthState truth = trajectory.at(times[k]);
    io::ImuRecord record;
    record.t = times[k];
    record.accel = truth.specific_force_body();
    record.gyro = truth.angular_rate_body();
    for (int axis = 0; axis < 3; ++axis) {
      const auto a = static_cast<std::uint64_t>(axis);
      if (k > 0) {
        accel_bias[axis] +=
            options.accel_bias_walk_mps2_per_sqrt_s * std::sqrt(dt) * noise.normal(k, a, 2);
        gyro_bias[axis] +=
            options.gyro_bias_walk_radps_per_sqrt_s * std::sqrt(dt) * noise.normal(k, a, 3);
      }
      record.accel[axis] += accel_bias[axis] + options.accel_noise_mps2 * noise.normal(k, a, 0);
      record.gyro[axis] += gyro_bias[axis] + options.gyro_noise_radps * noise.normal(k, a, 1);
    }
    // The sample is drawn (noise and bias walk are addressed by k) and then dropped, so an
    // outage leaves every other sample exactly as without it.
    if (!in_any_outage(options.outages, times[k])) records.push_back(record);
  }
  return records;
}

std::vector<io::WheelRecord> simulate_wheel(const Trajectory& trajectory,
                                            const WheelOptions& options, std::uint64_t seed) {
  std::vector<io::WheelRecord> records;
  if (!options.present) return records;
  const RandomStream noise(seed, Stream::kWheel);
  const double scale =
      1.0 + options.scale_factor_error + options.scale_factor_sigma * noise.normal(0x5CA1E);
  const auto times = sample_times(options.rate_hz, trajectory.duration_s());
  records.reserve(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const TruthState truth = trajectory.at(times[k]);
    const double measured = scale * truth.speed_mps + options.noise_mps * noise.normal(k);
    // An odometer counts wheel pulses: it reads no negative speed, and a wheel that does not
    // turn (a standstill) gives no pulse at all, so it reads exactly 0, not noise.
    records.push_back({times[k], truth.speed_mps > 0.0 ? std::max(0.0, measured) : 0.0});
  }
  return records;
}

std::vector<io::CompassRecord> simulate_compass(const Trajectory& trajectory,
                                                const CompassOptions& options, std::uint64_t seed) {
  std::vector<io::CompassRecord> records;
  if (!options.present) return records;
  const RandomStream noise(seed, Stream::kCompass);
  const double bias = options.bias_rad + options.bias_sigma_rad * noise.normal(0xB1A5);
  const auto times = sample_times(options.rate_hz, trajectory.duration_s());
  records.reserve(times.size());
  double disturbance = options.disturbance_sigma_rad * noise.normal(0xD157, 0);
  double last_travelled = 0.0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const TruthState truth = trajectory.at(times[k]);
    if (k > 0) {
      // Disturbance: AR(1) in travelled distance (a field fixed to the structure).
      const double rho =
          std::exp(-(truth.travelled_m - last_travelled) / options.disturbance_decorrelation_m);
      disturbance = rho * disturbance + std::sqrt(std::max(0.0, 1.0 - rho * rho)) *
                                            options.disturbance_sigma_rad * noise.normal(0xD157, k);
    }
    last_travelled = truth.travelled_m;
    const double measured =
        truth.yaw_rad + bias + disturbance + options.noise_rad * noise.normal(k);
    records.push_back({times[k], math::wrap_angle(measured)});
  }
  return records;
}

std::vector<io::OdometryRecord> simulate_odometry(const Trajectory& trajectory,
                                                  const OdometryOptions& options,
                                                  std::uint64_t seed) {
  std::vector<io::OdometryRecord> records;
  if (!options.present) return records;
  const RandomStream noise(seed, Stream::kOdometry);
  const double scale = 1.0 + options.speed_scale_factor_error;
  const auto times = sample_times(options.rate_hz, trajectory.duration_s());
  records.reserve(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    const TruthState truth = trajectory.at(times[k]);
    // As the wheel model: pulses give no negative speed and exactly 0 at a standstill.
    const double measured = scale * truth.speed_mps + options.speed_noise_mps * noise.normal(k, 0);
    const double speed = truth.speed_mps > 0.0 ? std::max(0.0, measured) : 0.0;
    // Rate of turn about body z (a gyro z or the differential wheel speeds / track width).
    const double yaw_rate = truth.angular_rate_body().z() + options.yaw_rate_bias_radps +
                            options.yaw_rate_noise_radps * noise.normal(k, 1);
    records.push_back({times[k], speed, yaw_rate});
  }
  return records;
}

}  // namespace tagnav::sim
