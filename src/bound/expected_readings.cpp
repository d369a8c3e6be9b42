// The bound of a scenario from its expected decoded readings (no noise drawn): every live
// tag transmits at its phase + k T_tx; each transmission is decoded with the probability
// that its strongest antenna clears the sensitivity and that no comparable packet overlaps
// it (pure ALOHA with capture, e^{-2G}); each antenna then reads it with the probability
// that its own power clears the sensitivity. The weights multiply the readings'
// information (docs/bound.md "Expected readings").
#include <algorithm>
#include <cmath>

#include "summary.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/bound/rssi_density.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/sim/centreline.hpp"
#include "tagnav/sim/rfid.hpp"
#include "tagnav/sim/simulate.hpp"
#include "tagnav/sim/trajectory.hpp"

namespace tagnav::bound {
namespace {

struct Link {
  double t = 0.0;
  io::TagId tag = 0;
  std::vector<double> mean_dbm;  // per antenna, -inf = out of range
  double strongest_dbm = -1e300;
};

}  // namespace

BoundResult compute_expected_bound(const sim::Scenario& scenario, std::uint64_t seed,
                                   const BoundOptions& options, const ProgressCallback& progress) {
  scenario.validate();
  const sim::ChannelOptions& channel = scenario.channel;
  const sim::Centreline centreline(scenario.road.centreline);
  const geo::Road road(
      centreline.road_spec(scenario.road.lane_widths_m, scenario.road.tunnel_height_m));
  const sim::Trajectory trajectory(centreline, scenario.motion);
  const double duration = trajectory.duration_s();

  // The drive without its noise: truth, sensor sample times (values unused), tags.
  io::Dataset d;
  d.meta.antennas = scenario.vehicle.antennas;
  d.meta.road = road.spec();
  d.meta.rssi_unit = channel.unit;
  d.tags = site::TagDatabase(sim::scenario_tags(scenario, road, seed));
  for (const double t : sim::sample_times(scenario.groundtruth_rate_hz, duration)) {
    const sim::TruthState truth = trajectory.at(t);
    d.groundtruth.push_back({t, truth.position_enu, truth.yaw_rad, truth.speed_mps, -1});
  }
  const auto& sensors = scenario.sensors;
  if (sensors.imu.present) {
    for (const double t : sim::sample_times(sensors.imu.rate_hz, duration)) {
      d.imu.push_back({t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    }
  }
  if (sensors.wheel.present) {
    for (const double t : sim::sample_times(sensors.wheel.rate_hz, duration)) {
      d.wheel.push_back({t, trajectory.at(t).speed_mps});
    }
  }
  if (sensors.compass.present) {
    for (const double t : sim::sample_times(sensors.compass.rate_hz, duration)) {
      d.compass.push_back({t, trajectory.at(t).yaw_rad});
    }
  }

  // Mean received power of every transmission at every antenna (the simulator's mean model,
  // sim/rfid.cpp, without shadowing and fading draws).
  const RssiNoiseDensity density(channel, channel.write_tag_r1);
  const auto outages = sim::receiver_outages(channel, seed, duration);
  double max_lever = 0.0;
  for (const auto& lever : scenario.vehicle.antennas) max_lever = std::max(max_lever, lever.norm());
  std::vector<Link> links;
  const auto& tags = d.tags.tags();
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const site::Tag& tag = tags[i];
    if (sim::tag_is_dead(channel, seed, tag.id)) continue;
    const double r1 = sim::tag_r1_dbm(channel, seed, tag.id);
    const geo::RoadCoordinates tag_road = road.project(tag.position_enu);
    const double phase = sim::tag_phase_s(channel, seed, tag.id);
    for (double start = phase; start + channel.air_time_s <= duration;
         start += channel.tx_interval_s) {
      const double t = start + channel.air_time_s;
      const sim::TruthState truth = trajectory.at(t);
      if ((truth.position_enu - tag.position_enu).norm() > channel.max_range_m + max_lever) {
        continue;
      }
      const Eigen::Matrix3d rotation = truth.rotation_body_to_enu();
      const double relative_yaw = truth.yaw_rad - truth.road_heading_rad;
      const double cr = std::cos(relative_yaw), sr = std::sin(relative_yaw);
      Link link;
      link.t = t;
      link.tag = tag.id;
      link.mean_dbm.assign(scenario.vehicle.antennas.size(), -1e300);
      for (std::size_t a = 0; a < scenario.vehicle.antennas.size(); ++a) {
        const Eigen::Vector3d& lever = scenario.vehicle.antennas[a];
        const double distance = (truth.position_enu + rotation * lever - tag.position_enu).norm();
        if (distance > channel.max_range_m) continue;
        const sim::LinkEnd antenna_road{truth.station_m + cr * lever.x() - sr * lever.y(),
                                        truth.offset_m + sr * lever.x() + cr * lever.y(),
                                        lever.z()};
        link.mean_dbm[a] = sim::mean_received_power_dbm(
            channel, r1, distance, {tag_road.station_m, tag_road.offset_m, tag_road.height_m},
            antenna_road);
        link.strongest_dbm = std::max(link.strongest_dbm, link.mean_dbm[a]);
      }
      if (link.strongest_dbm > -1e299) links.push_back(std::move(link));
    }
    if (progress && i % 64 == 0) {
      progress("expected readings",
               0.5 * static_cast<double>(i) / static_cast<double>(tags.size()));
    }
  }
  std::sort(links.begin(), links.end(),
            [](const Link& a, const Link& b) { return a.t != b.t ? a.t < b.t : a.tag < b.tag; });

  // Decoding probability: P(strongest antenna >= sensitivity) e^{-2G}, where the offered
  // load G counts the packets that can overlap (start within one air time either side, i.e.
  // the transmissions of tags heard around t, each 1/T_tx per second) and are not at least
  // capture_threshold_db weaker (mean powers), times the air time.
  auto heard = [&](double mean_dbm) {
    return 1.0 - density.cdf(channel.sensitivity_dbm - mean_dbm);
  };
  auto in_outage = [&](double t) {
    for (const auto& o : outages) {
      if (t >= o.start_s && t <= o.start_s + o.duration_s + channel.air_time_s) return true;
    }
    return false;
  };
  std::vector<double> weights;
  std::size_t lo = 0;
  const double window = channel.tx_interval_s * 0.5;  // neighbours' transmissions around t
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Link& link = links[i];
    if (in_outage(link.t)) continue;
    double decode = heard(link.strongest_dbm);
    if (channel.air_time_s > 0.0) {
      while (links[lo].t < link.t - window) ++lo;
      double interferers = 0.0;
      for (std::size_t j = lo; j < links.size() && links[j].t <= link.t + window; ++j) {
        if (j == i || links[j].tag == link.tag) continue;
        if (!(link.strongest_dbm - links[j].strongest_dbm >= channel.capture_threshold_db)) {
          interferers += heard(links[j].strongest_dbm);
        }
      }
      // `interferers` counts the comparable packets within +-T_tx/2: the rate 1/T_tx of each.
      const double load = interferers * channel.air_time_s / channel.tx_interval_s;
      decode *= std::exp(-2.0 * load);
    }
    for (std::size_t a = 0; a < link.mean_dbm.size(); ++a) {
      if (link.mean_dbm[a] < -1e299) continue;
      d.rfid.push_back({link.t, static_cast<int>(a), link.tag, link.mean_dbm[a]});
      weights.push_back(decode * heard(link.mean_dbm[a]));
    }
  }
  ProgressCallback inner;
  if (progress) {
    inner = [&](std::string_view stage, double f) { progress(stage, 0.5 + 0.5 * f); };
  }
  BoundResult result =
      detail::compute_weighted_bound(d, &weights, channel_information(scenario), options, inner);
  result.source = "scenario " + scenario.name + ", expected readings";
  return result;
}

}  // namespace tagnav::bound
