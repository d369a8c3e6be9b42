#pragma once
/// \file
/// The RFID reception process of the simulator: tag transmissions (every T_tx with a random
/// phase and jitter), per-antenna received power through the channel (channel.hpp), receiver
/// sensitivity and range, packet collisions (ALOHA with optional capture), outages and faults.
/// Streams through the drive in one-second chunks using the tag database's radius query, so
/// cost and memory follow the number of tags in range, not the road length.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "tagnav/geo/road.hpp"
#include "tagnav/io/records.hpp"
#include "tagnav/sim/channel.hpp"
#include "tagnav/sim/trajectory.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::sim {

/// Counts of what happened to the transmitted packets (every packet lands in one bucket).
struct RfidStats {
  std::size_t transmitted = 0;  ///< packets sent by live tags near the vehicle
  std::size_t not_heard = 0;    ///< below sensitivity / out of range at every antenna
  std::size_t collided = 0;     ///< lost to an overlapping packet (ALOHA)
  std::size_t outage = 0;       ///< lost during a receiver outage
  std::size_t received = 0;     ///< decoded packets
  std::size_t readings = 0;     ///< rfid.csv rows (one per antenna that heard a decoded packet)
  std::size_t outliers = 0;     ///< readings with an injected outlier
  std::size_t dead_tags = 0;    ///< tags of the database that never transmit
  std::size_t max_active_links = 0;  ///< peak shadowing states held (memory check)
};

/// True r(1) of a tag [dBm]: options.r1_dbm plus the tag-to-tag spread (kWorld stream).
[[nodiscard]] double tag_r1_dbm(const ChannelOptions& options, std::uint64_t seed, io::TagId id);
/// Whether a tag is dead (fault injection, kWorld stream).
[[nodiscard]] bool tag_is_dead(const ChannelOptions& options, std::uint64_t seed, io::TagId id);
/// Transmit phase of a tag in [0, T_tx) [s] (kWorld stream).
[[nodiscard]] double tag_phase_s(const ChannelOptions& options, std::uint64_t seed, io::TagId id);
/// Receiver outage intervals over [0, duration_s]: the fixed ones plus the random ones
/// (kChannel stream), sorted by start.
[[nodiscard]] std::vector<Outage> receiver_outages(const ChannelOptions& options,
                                                   std::uint64_t seed, double duration_s);

/// Simulates every RFID reading of the drive. `antennas_body` are lever arms (body frame,
/// metres, z above the road surface). Records are sorted by (t, antenna, tag_id).
/// `stats` may be null.
[[nodiscard]] std::vector<io::RfidRecord> simulate_rfid(
    const Trajectory& trajectory, const geo::Road& road, const site::TagDatabase& tags,
    const std::vector<Eigen::Vector3d>& antennas_body, const ChannelOptions& options,
    std::uint64_t seed, RfidStats* stats = nullptr);

}  // namespace tagnav::sim
