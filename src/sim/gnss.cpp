// The GNSS receiver of the simulator (sensors.hpp: simulate_gnss). Docs: docs/scenarios.md
// (sensors.gnss), docs/simulator.md.

#include <algorithm>
#include <cmath>

#include "tagnav/math/angles.hpp"
#include "tagnav/sim/random.hpp"
#include "tagnav/sim/sensors.hpp"

namespace tagnav::sim {
namespace {
// Second key of the kGnss stream per draw (part of the output's definition: do not change);
// the first is the epoch.
constexpr std::uint64_t kKeyPosition = 0;  // + axis 0..2
constexpr std::uint64_t kKeySpeed = 3;
constexpr std::uint64_t kKeyCourse = 4;

bool covered_at(const std::vector<CoveredSection>& covered, double station_m) {
  return std::any_of(covered.begin(), covered.end(), [&](const CoveredSection& c) {
    return station_m >= c.start_station_m && station_m < c.end_station_m;
  });
}
}  // namespace

std::vector<io::GnssRecord> simulate_gnss(const Trajectory& trajectory, const GnssOptions& options,
                                          std::uint64_t seed) {
  std::vector<io::GnssRecord> records;
  if (!options.present) return records;
  const RandomStream random(seed, Stream::kGnss);
  const double dt = 1.0 / options.rate_hz;
  // First-order Gauss-Markov error per axis, e_k = rho e_{k-1} + sqrt(1 - rho^2) sigma w_k,
  // started stationary (e_0 = sigma w_0): the same sigma at every epoch, correlated over
  // correlation_time_s. rho = 0 is white noise.
  const double rho =
      options.correlation_time_s > 0.0 ? std::exp(-dt / options.correlation_time_s) : 0.0;
  const double innovation = std::sqrt(std::max(0.0, 1.0 - rho * rho));
  const Eigen::Vector3d sigma(options.noise_h_m, options.noise_h_m, options.noise_v_m);
  const double reported_h = std::max(options.noise_h_m, options.min_reported_sigma_m);
  const double reported_v = std::max(options.noise_v_m, options.min_reported_sigma_m);
  Eigen::Vector3d error = Eigen::Vector3d::Zero();
  const auto times = sample_times(options.rate_hz, trajectory.duration_s());
  records.reserve(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    // The error process runs through covered sections and outages (the realisation of one
    // fix does not depend on which fixes were dropped).
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
      const double w = random.normal(k, kKeyPosition + static_cast<std::uint64_t>(axis));
      error[axis] = k == 0 ? sigma[axis] * w : rho * error[axis] + innovation * sigma[axis] * w;
    }
    const TruthState truth = trajectory.at(times[k]);
    if (covered_at(options.covered, truth.station_m)) continue;
    if (in_any_outage(options.outages, times[k])) continue;
    io::GnssRecord fix;
    fix.t = times[k];
    fix.position = truth.position_enu + error;
    fix.sigma_h_m = reported_h;
    if (options.height) {
      fix.sigma_v_m = reported_v;
    } else {
      fix.position.z() = 0.0;  // a 2-D fix (gnss.csv: no height)
      fix.sigma_v_m = 0.0;
    }
    if (options.velocity) {
      const double ground_speed = std::hypot(truth.velocity_enu.x(), truth.velocity_enu.y());
      fix.speed_mps =
          std::max(0.0, ground_speed + options.speed_noise_mps * random.normal(k, kKeySpeed));
      // The course of a standing receiver is noise: receivers leave it out at low speed.
      if (ground_speed >= options.course_min_speed_mps && ground_speed > 0.0) {
        const double course = std::atan2(truth.velocity_enu.y(), truth.velocity_enu.x());
        fix.course_rad =
            math::wrap_angle(course + options.course_noise_rad * random.normal(k, kKeyCourse));
      }
    }
    records.push_back(fix);
  }
  return records;
}

}  // namespace tagnav::sim
