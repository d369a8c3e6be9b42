#pragma once
/// \file
/// The named hardware profiles of the simulator, in ONE place: `togashi` (T: NIRE-Type2
/// active tags at 312 MHz, 1..8 antennas, e-nuvo IMU-Z Lite at 30 Hz) and `song` (S: NWR-01
/// reader / NWI-01 tags at 433 MHz, normalised 0-255 RSS, Crossbow IMU-440 at 100 Hz, wheel
/// speed 100 Hz, compass 10 Hz), plus S §6.1's three calibration channels.
///
/// Values the papers state are cited; every other value is PROVISIONAL (so marked in
/// src/sim/profiles_togashi.cpp and profiles_song.cpp, the only place they are set) until a
/// figure of the paper constrains it: each is calibrated once so that the paper's own method
/// lands near its published figures (SPEC §3 "Profiles"), with the runs recorded in
/// docs/reproduction/togashi.md and docs/reproduction/song.md.

#include <string>
#include <string_view>

#include "tagnav/sim/channel.hpp"
#include "tagnav/sim/sensors.hpp"

namespace tagnav::sim {

/// A named hardware profile.
enum class Profile { kTogashi, kSong };

/// S §6.1 calibration sites (S Table 1 rows).
enum class CalibrationSite { kLaboratory, kOutdoor, kTunnel };

/// Profile by name ("togashi", "song"); throws tagnav::Error(field "profile") otherwise.
[[nodiscard]] Profile profile_from_name(std::string_view name);
[[nodiscard]] std::string_view profile_name(Profile profile);
/// Calibration site by name ("laboratory", "outdoor", "tunnel"); throws tagnav::Error.
[[nodiscard]] CalibrationSite calibration_site_from_name(std::string_view name);

/// RF channel of a profile (open-road log-distance for togashi, tunnel image model for song;
/// the scenario's road supplies tunnel width and height).
[[nodiscard]] ChannelOptions channel_profile(Profile profile);
/// In-vehicle sensors of a profile.
[[nodiscard]] SensorOptions sensor_profile(Profile profile);
/// Channel of one of S's calibration sites (S §6.1, Table 1), in S's normalised unit.
[[nodiscard]] ChannelOptions calibration_channel(CalibrationSite site);

/// Default antenna/tag mounting heights of a profile [m above the road surface] (PROVISIONAL).
struct MountingHeights {
  double antenna_m = 0.0;
  double tag_m = 0.0;
};
[[nodiscard]] MountingHeights mounting_heights(Profile profile);

}  // namespace tagnav::sim
