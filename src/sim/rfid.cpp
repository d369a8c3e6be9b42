#include "tagnav/sim/rfid.hpp"

#include <algorithm>
#include <cmath>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/random.hpp"

namespace tagnav::sim {
namespace {

// Keys of the kWorld / kChannel streams (part of the output definition: do not change).
constexpr std::uint64_t kKeyR1 = 0x0071;
constexpr std::uint64_t kKeyDead = 0xDEAD;
constexpr std::uint64_t kKeyPhase = 0x9A5E;
constexpr std::uint64_t kKeyJitter = 0x717;
constexpr std::uint64_t kKeyOutage = 0x07A9E;
constexpr std::uint64_t kKeyShadowing = 0x5AD;
constexpr std::uint64_t kMaxAntennas = 1024;  // link key = tag id * 1024 + antenna

constexpr double kChunkS = 1.0;  // streaming chunk; also bounds the radius-query margin

struct Packet {
  double start_s = 0.0;
  io::TagId tag_id = 0;
  double power_dbm = -1e300;     // strongest antenna (collision/capture decisions)
  std::vector<double> rssi_dbm;  // per antenna, -inf = not heard
  std::uint64_t index = 0;       // transmission counter k of the tag
};

struct TagGeometry {
  LinkEnd road;
  double r1_dbm = 0.0;
  double phase_s = 0.0;
  bool dead = false;
};

}  // namespace

double tag_r1_dbm(const ChannelOptions& options, std::uint64_t seed, io::TagId id) {
  return options.r1_dbm +
         options.r1_spread_db * RandomStream(seed, Stream::kWorld).normal(id, 0, kKeyR1);
}

bool tag_is_dead(const ChannelOptions& options, std::uint64_t seed, io::TagId id) {
  return RandomStream(seed, Stream::kWorld).uniform(id, 0, kKeyDead) < options.dead_tag_fraction;
}

double tag_phase_s(const ChannelOptions& options, std::uint64_t seed, io::TagId id) {
  return options.tx_interval_s * RandomStream(seed, Stream::kWorld).uniform(id, 0, kKeyPhase);
}

std::vector<Outage> receiver_outages(const ChannelOptions& options, std::uint64_t seed,
                                     double duration_s) {
  std::vector<Outage> outages = options.outages;
  if (options.outage_rate_per_min > 0.0) {
    const RandomStream random(seed, Stream::kChannel);
    const double rate_per_s = options.outage_rate_per_min / 60.0;
    double t = 0.0;
    for (std::uint64_t i = 0;; ++i) {
      t += -std::log(random.uniform(kKeyOutage, i, 0)) / rate_per_s;  // Poisson arrivals
      if (t > duration_s) break;
      outages.push_back(
          {t, -std::log(random.uniform(kKeyOutage, i, 1)) * options.outage_mean_duration_s});
    }
  }
  std::sort(outages.begin(), outages.end(),
            [](const Outage& a, const Outage& b) { return a.start_s < b.start_s; });
  return outages;
}

std::vector<io::RfidRecord> simulate_rfid(const Trajectory& trajectory, const geo::Road& road,
                                          const site::TagDatabase& tags,
                                          const std::vector<Eigen::Vector3d>& antennas_body,
                                          const ChannelOptions& options, std::uint64_t seed,
                                          RfidStats* stats) {
  RfidStats local_stats;
  RfidStats& st = stats != nullptr ? *stats : local_stats;
  st = RfidStats{};
  std::vector<io::RfidRecord> records;
  if (tags.empty() || antennas_body.empty()) return records;
  TAGNAV_CHECK(antennas_body.size() < kMaxAntennas, "too many antennas");

  const RandomStream world(seed, Stream::kWorld);
  const RandomStream channel(seed, Stream::kChannel);
  ShadowingField shadowing(options.shadowing_sigma_db, options.shadowing_decorrelation_m, channel);

  // Per-tag constants: road coordinates (for the image model), r(1), phase, fault state.
  std::vector<TagGeometry> geometry(tags.size());
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const auto& tag = tags.tags()[i];
    const geo::RoadCoordinates rc = road.project(tag.position_enu);
    geometry[i].road = {rc.station_m, rc.offset_m, rc.height_m};
    geometry[i].r1_dbm = tag_r1_dbm(options, seed, tag.id);
    geometry[i].phase_s = tag_phase_s(options, seed, tag.id);
    geometry[i].dead = tag_is_dead(options, seed, tag.id);
    if (geometry[i].dead) ++st.dead_tags;
  }
  const auto outages = receiver_outages(options, seed, trajectory.duration_s());
  auto in_outage = [&](double t0, double t1) {
    // Few outages: a linear scan from a lower bound is enough.
    auto it = std::upper_bound(outages.begin(), outages.end(), t1,
                               [](double value, const Outage& o) { return value < o.start_s; });
    while (it != outages.begin()) {
      --it;
      if (it->start_s + it->duration_s >= t0) return true;
      if (it->start_s + 1e4 < t0) break;  // outages are far shorter than this
    }
    return false;
  };

  double max_lever = 0.0;
  for (const auto& lever : antennas_body) max_lever = std::max(max_lever, lever.norm());
  const std::size_t n_antennas = antennas_body.size();
  const double period = options.tx_interval_s;
  const double jitter = options.tx_jitter_s;
  const double air_time = options.air_time_s;
  const double duration = trajectory.duration_s();
  const double last_start = duration - air_time;  // the reading time t_start + air_time <= duration

  std::vector<Packet> pending;  // sorted by start; [0, first_open) are already decided
  std::size_t first_open = 0;

  auto decide = [&](std::size_t i) {
    const Packet& p = pending[i];
    if (in_outage(p.start_s, p.start_s + air_time)) {
      ++st.outage;
      return;
    }
    if (air_time > 0.0) {
      // Pure ALOHA with optional capture: p is lost if any overlapping heard packet is not
      // at least capture_threshold_db weaker.
      auto kills = [&](std::size_t j) {
        return !(p.power_dbm - pending[j].power_dbm >= options.capture_threshold_db);
      };
      for (std::size_t j = i; j-- > 0 && p.start_s - pending[j].start_s < air_time;) {
        if (kills(j)) {
          ++st.collided;
          return;
        }
      }
      for (std::size_t j = i + 1; j < pending.size() && pending[j].start_s - p.start_s < air_time;
           ++j) {
        if (kills(j)) {
          ++st.collided;
          return;
        }
      }
    }
    ++st.received;
    const double t = p.start_s + air_time;
    for (std::size_t a = 0; a < n_antennas; ++a) {
      double power = p.rssi_dbm[a];
      if (!(power >= options.sensitivity_dbm)) continue;
      const std::uint64_t key = static_cast<std::uint64_t>(a) * 4;
      if (options.outlier_probability > 0.0 &&
          channel.uniform(p.tag_id, p.index, key + 1) < options.outlier_probability) {
        power += options.outlier_offset_db +
                 options.outlier_sigma_db * channel.normal(p.tag_id, p.index, key + 2);
        ++st.outliers;
      }
      records.push_back({t, static_cast<int>(a), p.tag_id, to_output_unit(options, power)});
      ++st.readings;
    }
  };

  std::vector<Packet> fresh;
  for (std::uint64_t chunk = 0;; ++chunk) {
    const double t0 = static_cast<double>(chunk) * kChunkS;
    if (t0 > last_start) break;
    const double t1 = t0 + kChunkS;
    const TruthState a = trajectory.at(t0);
    const TruthState b = trajectory.at(std::min(t1, duration));
    const Eigen::Vector3d centre = 0.5 * (a.position_enu + b.position_enu);
    const double radius =
        options.max_range_m + max_lever + 0.5 * (b.travelled_m - a.travelled_m) + 1.0;
    std::vector<std::size_t> candidates = tags.within_radius(centre, radius);
    std::sort(candidates.begin(), candidates.end());  // deterministic order

    fresh.clear();
    for (const std::size_t index : candidates) {
      const auto& tag = tags.tags()[index];
      const TagGeometry& g = geometry[index];
      if (g.dead) continue;
      const double first = std::ceil((t0 - g.phase_s - jitter) / period);
      const double last = std::floor((t1 - g.phase_s + jitter) / period);
      for (double kd = std::max(0.0, first); kd <= last; kd += 1.0) {
        const auto k = static_cast<std::uint64_t>(kd);
        const double start =
            g.phase_s + kd * period + jitter * (2.0 * world.uniform(tag.id, k, kKeyJitter) - 1.0);
        if (start < t0 || start >= t1 || start < 0.0 || start > last_start) continue;
        ++st.transmitted;
        const TruthState truth = trajectory.at(start + air_time);
        const Eigen::Matrix3d rotation = truth.rotation_body_to_enu();
        const double relative_yaw = truth.yaw_rad - truth.road_heading_rad;
        const double cr = std::cos(relative_yaw), sr = std::sin(relative_yaw);
        Packet packet;
        packet.start_s = start;
        packet.tag_id = tag.id;
        packet.index = k;
        packet.rssi_dbm.assign(n_antennas, -std::numeric_limits<double>::infinity());
        for (std::size_t ant = 0; ant < n_antennas; ++ant) {
          const Eigen::Vector3d& lever = antennas_body[ant];
          const Eigen::Vector3d p_antenna_enu = truth.position_enu + rotation * lever;
          const double distance = (p_antenna_enu - tag.position_enu).norm();
          if (distance > options.max_range_m) continue;
          const LinkEnd antenna_road{truth.station_m + cr * lever.x() - sr * lever.y(),
                                     truth.offset_m + sr * lever.x() + cr * lever.y(), lever.z()};
          const double mean =
              mean_received_power_dbm(options, g.r1_dbm, distance, g.road, antenna_road);
          const std::uint64_t link = tag.id * kMaxAntennas + ant;
          const double shadow = shadowing.sample(link ^ (kKeyShadowing << 48U), truth.travelled_m);
          const std::uint64_t key = static_cast<std::uint64_t>(ant) * 4;
          const double fade = fading_gain_db(options, channel.normal(tag.id, k, key),
                                             channel.normal2(tag.id, k, key));
          const double power = mean + shadow + fade;
          packet.rssi_dbm[ant] = power;
          packet.power_dbm = std::max(packet.power_dbm, power);
        }
        if (!(packet.power_dbm >= options.sensitivity_dbm)) {
          ++st.not_heard;  // not decodable, and too weak to disturb the receiver
          continue;
        }
        fresh.push_back(std::move(packet));
      }
    }
    std::sort(fresh.begin(), fresh.end(), [](const Packet& x, const Packet& y) {
      return x.start_s != y.start_s ? x.start_s < y.start_s : x.tag_id < y.tag_id;
    });
    for (auto& packet : fresh) pending.push_back(std::move(packet));

    // Decide every packet whose possible overlaps (starts < start + air_time) are all known.
    const bool final_chunk = t1 > last_start;
    while (first_open < pending.size() &&
           (final_chunk || pending[first_open].start_s + air_time <= t1)) {
      decide(first_open);
      ++first_open;
    }
    // Drop decided packets that can no longer overlap an undecided one.
    const double horizon =
        first_open < pending.size() ? pending[first_open].start_s - air_time : t1;
    std::size_t drop = 0;
    while (drop < first_open && pending[drop].start_s < horizon) ++drop;
    pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(drop));
    first_open -= drop;

    st.max_active_links = std::max(st.max_active_links, shadowing.active_links());
    // A link unseen for 10 decorrelation distances has correlation e^-10: start it afresh.
    shadowing.prune(b.travelled_m,
                    10.0 * options.shadowing_decorrelation_m + 2.0 * options.max_range_m);
    if (final_chunk) break;
  }
  std::sort(records.begin(), records.end(), [](const io::RfidRecord& x, const io::RfidRecord& y) {
    if (x.t != y.t) return x.t < y.t;
    if (x.antenna != y.antenna) return x.antenna < y.antenna;
    return x.tag_id < y.tag_id;
  });
  return records;
}

}  // namespace tagnav::sim
