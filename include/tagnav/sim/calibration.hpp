#pragma once
/// \file
/// Calibration samples by S §6.1's protocol, for training and checking ranging models
/// (S Table 1): the tag is placed at distances 0-1.5 m every 0.1 m and 1.5-9 m every 0.25 m
/// from the reader, four tags at each location, five minutes of readings at 1 Hz, and the
/// mean RSS of each location is taken as its true value. Written as CSV `distance,rssi,tag_id`.

#include <cstdint>
#include <string>
#include <vector>

#include "tagnav/io/records.hpp"
#include "tagnav/sim/channel.hpp"
#include "tagnav/sim/profiles.hpp"

namespace tagnav::sim {

/// Protocol and geometry. Defaults are S §6.1's protocol.
struct CalibrationOptions {
  CalibrationSite site = CalibrationSite::kTunnel;
  int tags = 4;                  ///< tags per location (S: 4), >= 1
  double duration_s = 300.0;     ///< collecting time per location (S: five minutes), > 0
  double rate_hz = 1.0;          ///< reading rate (S: RFID output 1 Hz), > 0
  double reader_height_m = 1.0;  ///< PROVISIONAL: both on stands 1 m above the floor
  double tag_height_m = 1.0;     ///< PROVISIONAL
  /// Reader-tag distances along the site [m], each in (0, 10000]; empty = S §6.1's
  /// (calibration_distances()). A survey of a long-range channel (T: 40 m) needs more.
  std::vector<double> distances;
  std::uint64_t seed = 1;
  void validate() const;  ///< throws tagnav::Error
};

/// One (distance, RSSI) sample; rssi in the channel's unit (S: normalised 0-255).
struct CalibrationSample {
  double distance_m = 0.0;
  double rssi = 0.0;
  io::TagId tag_id = 0;
};

/// Raw readings and per-location means.
struct CalibrationData {
  ChannelOptions channel;                ///< the channel used
  std::vector<CalibrationSample> raw;    ///< every reading received
  std::vector<CalibrationSample> means;  ///< mean per location and tag (what S fits)
};

/// S §6.1 distances: 0.1, 0.2, .. 1.5 m, then 1.75, 2.0, .. 9.0 m (45 locations; 0 m is
/// skipped: the far-field laws are undefined there).
[[nodiscard]] std::vector<double> calibration_distances();

/// Generates the samples for options.site (channel from calibration_channel()).
[[nodiscard]] CalibrationData generate_calibration_samples(const CalibrationOptions& options);
/// Same with an explicit channel (e.g. a scenario's).
[[nodiscard]] CalibrationData generate_calibration_samples(const CalibrationOptions& options,
                                                           const ChannelOptions& channel);

/// Writes `distance,rssi,tag_id` CSV (header row, '#' comment lines first). Throws
/// tagnav::Error when the file cannot be written.
void write_calibration_csv(const std::vector<CalibrationSample>& samples, const std::string& path,
                           const std::string& comment);

}  // namespace tagnav::sim
