#pragma once
/// \file
/// A time interval in which a simulated sensor delivers nothing (fault injection): the RFID
/// receiver (ChannelOptions::outages) or the IMU (ImuOptions::outages).

#include <vector>

namespace tagnav::sim {

/// A sensor outage interval [start_s, start_s + duration_s).
struct Outage {
  double start_s = 0.0;     ///< [s], >= 0
  double duration_s = 0.0;  ///< [s], > 0
};

/// Whether t lies in one of `outages` (half-open intervals).
[[nodiscard]] inline bool in_any_outage(const std::vector<Outage>& outages, double t) {
  for (const Outage& o : outages) {
    if (t >= o.start_s && t < o.start_s + o.duration_s) return true;
  }
  return false;
}

}  // namespace tagnav::sim
