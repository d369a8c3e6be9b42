#include "tagnav/sim/calibration.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/random.hpp"

namespace tagnav::sim {
namespace {
constexpr std::uint64_t kKeyStatic = 0x57A7;
constexpr std::uint64_t kKeySample = 0x5A3B;
}  // namespace

void CalibrationOptions::validate() const {
  if (tags < 1 || tags > 1000) throw Error("", 0, "tags", "expected 1 to 1000 tags per location");
  if (!(duration_s > 0.0) || duration_s > 86400.0)
    throw Error("", 0, "duration_s", "expected a duration in (0, 86400] s");
  if (!(rate_hz > 0.0) || rate_hz > 1000.0)
    throw Error("", 0, "rate_hz", "expected a rate in (0, 1000] Hz");
  if (reader_height_m < 0.0 || tag_height_m < 0.0)
    throw Error("", 0, "height", "expected heights >= 0 m");
  for (const double d : distances) {
    if (!(d > 0.0) || d > 10000.0)
      throw Error("", 0, "distances", "expected distances in (0, 10000] m");
  }
}

std::vector<double> calibration_distances() {
  std::vector<double> distances;
  for (int i = 1; i <= 15; ++i) distances.push_back(0.1 * i);         // 0-1.5 m every 0.1 m
  for (int i = 1; i <= 30; ++i) distances.push_back(1.5 + 0.25 * i);  // 1.5-9 m every 0.25 m
  return distances;
}

CalibrationData generate_calibration_samples(const CalibrationOptions& options) {
  return generate_calibration_samples(options, calibration_channel(options.site));
}

CalibrationData generate_calibration_samples(const CalibrationOptions& options,
                                             const ChannelOptions& channel) {
  options.validate();
  channel.validate();
  CalibrationData data;
  data.channel = channel;
  const RandomStream random(options.seed, Stream::kCalibration);
  const auto samples_per_location =
      static_cast<std::uint64_t>(std::floor(options.duration_s * options.rate_hz));
  const auto distances = options.distances.empty() ? calibration_distances() : options.distances;
  for (std::size_t location = 0; location < distances.size(); ++location) {
    const double d = distances[location];
    for (int t = 0; t < options.tags; ++t) {
      const auto tag_id = static_cast<io::TagId>(t + 1);
      // Reader and tag on the axis of the site (offset 0), d apart along it.
      const LinkEnd reader{0.0, 0.0, options.reader_height_m};
      const LinkEnd tag{d, 0.0, options.tag_height_m};
      const double dz = options.reader_height_m - options.tag_height_m;
      const double distance = std::sqrt(d * d + dz * dz);
      const double r1 = channel.r1_dbm + channel.r1_spread_db * random.normal(tag_id, 0, 0x0071);
      const double mean = mean_received_power_dbm(channel, r1, distance, tag, reader);
      // Static shadowing of this placement (the tag stays put for five minutes).
      const double placement =
          channel.shadowing_sigma_db * random.normal(tag_id, location, kKeyStatic);
      double sum = 0.0;
      std::size_t received = 0;
      for (std::uint64_t k = 0; k < samples_per_location; ++k) {
        const std::uint64_t key = (static_cast<std::uint64_t>(location) << 32U) | k;
        const double fade = fading_gain_db(channel, random.normal(tag_id, key, kKeySample),
                                           random.normal2(tag_id, key, kKeySample));
        const double power = mean + placement + fade;
        if (power < channel.sensitivity_dbm || distance > channel.max_range_m) continue;
        const double rssi = to_output_unit(channel, power);
        data.raw.push_back({d, rssi, tag_id});
        sum += rssi;
        ++received;
      }
      if (received > 0) data.means.push_back({d, sum / static_cast<double>(received), tag_id});
    }
  }
  return data;
}

void write_calibration_csv(const std::vector<CalibrationSample>& samples, const std::string& path,
                           const std::string& comment) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(path, 0, "", "cannot write calibration samples");
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out << "# " << line << '\n';
  out << "distance,rssi,tag_id\n";
  char row[96];
  for (const auto& s : samples) {
    std::snprintf(row, sizeof row, "%.3f,%.4f,%llu\n", s.distance_m, s.rssi,
                  static_cast<unsigned long long>(s.tag_id));
    out << row;
  }
  if (!out) throw Error(path, 0, "", "cannot write calibration samples");
}

}  // namespace tagnav::sim
