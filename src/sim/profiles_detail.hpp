#pragma once
// The per-profile value sets behind include/tagnav/sim/profiles.hpp, one file each
// (profiles_togashi.cpp, profiles_song.cpp).
#include "tagnav/sim/profiles.hpp"

namespace tagnav::sim::detail {

[[nodiscard]] ChannelOptions togashi_channel();
[[nodiscard]] SensorOptions togashi_sensors();
[[nodiscard]] MountingHeights togashi_mounting();
[[nodiscard]] ChannelOptions song_channel();
[[nodiscard]] SensorOptions song_sensors();
[[nodiscard]] MountingHeights song_mounting();

}  // namespace tagnav::sim::detail
