// Profile names and dispatch; each profile's values live in profiles_<name>.cpp.
#include "tagnav/sim/profiles.hpp"

#include "profiles_detail.hpp"
#include "tagnav/core/error.hpp"

namespace tagnav::sim {

Profile profile_from_name(std::string_view name) {
  if (name == "togashi") return Profile::kTogashi;
  if (name == "song") return Profile::kSong;
  throw Error("", 0, "profile",
              "unknown profile '" + std::string(name) + "' (expected togashi or song)");
}

std::string_view profile_name(Profile profile) {
  return profile == Profile::kTogashi ? "togashi" : "song";
}

CalibrationSite calibration_site_from_name(std::string_view name) {
  if (name == "laboratory") return CalibrationSite::kLaboratory;
  if (name == "outdoor") return CalibrationSite::kOutdoor;
  if (name == "tunnel") return CalibrationSite::kTunnel;
  throw Error("", 0, "calibration channel",
              "unknown calibration channel '" + std::string(name) +
                  "' (expected laboratory, outdoor or tunnel)");
}

ChannelOptions channel_profile(Profile profile) {
  return profile == Profile::kTogashi ? detail::togashi_channel() : detail::song_channel();
}

SensorOptions sensor_profile(Profile profile) {
  return profile == Profile::kTogashi ? detail::togashi_sensors() : detail::song_sensors();
}

MountingHeights mounting_heights(Profile profile) {
  return profile == Profile::kTogashi ? detail::togashi_mounting() : detail::song_mounting();
}

}  // namespace tagnav::sim
