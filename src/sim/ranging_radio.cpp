// The ranging radio of the simulator (sensors.hpp: simulate_ranges): a UWB-like two-way
// ranging radio on one vehicle antenna, measuring every tag / anchor within range once per
// epoch. Docs: docs/scenarios.md (sensors.ranges), docs/simulator.md.

#include <algorithm>
#include <cmath>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/random.hpp"
#include "tagnav/sim/sensors.hpp"

namespace tagnav::sim {
namespace {
// Third key of the kRanges stream per draw (part of the output's definition: do not change).
constexpr std::uint64_t kKeyNoise = 0;
constexpr std::uint64_t kKeyNlos = 1;
constexpr std::uint64_t kKeyNlosExcess = 2;
constexpr std::uint64_t kKeyDropout = 3;
}  // namespace

std::vector<io::RangeRecord> simulate_ranges(const Trajectory& trajectory,
                                             const site::TagDatabase& tags,
                                             const std::vector<Eigen::Vector3d>& antennas_body,
                                             const RangesOptions& options, std::uint64_t seed) {
  std::vector<io::RangeRecord> records;
  if (!options.present || tags.empty()) return records;
  if (options.antenna < 0 || static_cast<std::size_t>(options.antenna) >= antennas_body.size()) {
    throw Error("", 0, "ranges.antenna",
                "antenna " + std::to_string(options.antenna) + " does not exist (the vehicle has " +
                    std::to_string(antennas_body.size()) + " antennas)");
  }
  const Eigen::Vector3d lever = antennas_body[static_cast<std::size_t>(options.antenna)];
  const RandomStream random(seed, Stream::kRanges);
  // A noise-free radio states nothing (a stated sigma must be > 0; 0 = not stated).
  const double stated_sigma = options.write_sigma ? options.noise_m : 0.0;
  const auto times = sample_times(options.rate_hz, trajectory.duration_s());
  std::vector<std::size_t> in_range;
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (in_any_outage(options.outages, times[k])) continue;
    const TruthState truth = trajectory.at(times[k]);
    const Eigen::Vector3d antenna = truth.position_enu + truth.rotation_body_to_enu() * lever;
    in_range = tags.within_radius(antenna, options.max_range_m);
    // Tag-id order within an epoch: deterministic whatever order the radius query returns.
    std::sort(in_range.begin(), in_range.end(),
              [&](std::size_t a, std::size_t b) { return tags.tags()[a].id < tags.tags()[b].id; });
    for (const std::size_t index : in_range) {
      const site::Tag& tag = tags.tags()[index];
      // Every draw is addressed by (epoch, tag id): one tag's realisation does not depend on
      // which other tags were in range.
      if (random.uniform(k, tag.id, kKeyDropout) < options.dropout_probability) continue;
      double range = (tag.position_enu - antenna).norm();
      range += options.noise_m * random.normal(k, tag.id, kKeyNoise);
      if (random.uniform(k, tag.id, kKeyNlos) < options.nlos_probability) {
        // A reflected path is longer than the direct one: an exponential excess, never short.
        range += -options.nlos_bias_mean_m * std::log(random.uniform(k, tag.id, kKeyNlosExcess));
      }
      // A radio reports no negative distance (its antenna-delay calibration clamps at 0).
      records.push_back({times[k], options.antenna, tag.id, std::max(0.0, range), stated_sigma});
    }
  }
  return records;
}

}  // namespace tagnav::sim
