#include "tagnav/sim/simulate.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/centreline.hpp"
#include "tagnav/sim/sensors.hpp"
#include "tagnav/sim/trajectory.hpp"
#include "tagnav/site/layout.hpp"

namespace tagnav::sim {

geo::RoadSpec scenario_road_spec(const Scenario& scenario) {
  const Centreline centreline(scenario.road.centreline);
  return centreline.road_spec(scenario.road.lane_widths_m, scenario.road.tunnel_height_m);
}

std::vector<site::Tag> layout_tags(const TagLayoutScenario& layout, const geo::Road& road) {
  switch (layout.kind) {
    case TagLayoutScenario::Kind::kBoundaries:
      return site::boundary_layout(road, layout.boundaries);
    case TagLayoutScenario::Kind::kWalls:
      return site::wall_layout(road, layout.walls);
    case TagLayoutScenario::Kind::kClustered:
      return site::cluster_layout(road, layout.clustered);
    case TagLayoutScenario::Kind::kExplicit:
      break;
  }
  return layout.explicit_tags;
}

std::vector<site::Tag> scenario_tags(const Scenario& scenario, const geo::Road& road,
                                     std::uint64_t seed) {
  std::vector<site::Tag> tags;
  for (const auto& layout : scenario.tags) {
    const std::vector<site::Tag> generated = layout_tags(layout, road);
    tags.insert(tags.end(), generated.begin(), generated.end());
  }
  for (auto& tag : tags) {
    // Without an RFID reader (channel.present false) the tags are ranging anchors: no
    // transmit interval to state.
    if (!scenario.channel.present) continue;
    tag.tx_interval_s = scenario.channel.tx_interval_s;
    if (scenario.channel.write_tag_r1) {
      const double r1_dbm = tag_r1_dbm(scenario.channel, seed, tag.id);
      // tags.csv carries r1 in the dataset's RSSI unit (unquantised).
      tag.r1 =
          scenario.channel.unit == io::RssiUnit::kNormalised255
              ? 255.0 * (r1_dbm - scenario.channel.normalised_dbm_at_0) /
                    (scenario.channel.normalised_dbm_at_255 - scenario.channel.normalised_dbm_at_0)
              : r1_dbm;
    }
  }
  return tags;
}

namespace {

std::string describe(const Scenario& scenario, std::uint64_t seed) {
  std::ostringstream text;
  text << "tagnav " << TAGNAV_VERSION << " simulator; scenario '" << scenario.name << "'";
  if (!scenario.source.empty()) text << " (" << scenario.source << ")";
  text << "; seed " << seed;
  const auto& c = scenario.channel;
  if (c.unit == io::RssiUnit::kNormalised255) {
    char mapping[160];
    std::snprintf(mapping, sizeof mapping,
                  "; rssi normalised255 = 255 * (P_dBm - (%.6g)) / (%.6g - (%.6g))",
                  c.normalised_dbm_at_0, c.normalised_dbm_at_255, c.normalised_dbm_at_0);
    text << mapping;
  }
  return text.str();
}

}  // namespace

io::Dataset simulate(const Scenario& scenario, std::uint64_t seed, const ProgressCallback& progress,
                     SimulationSummary* summary) {
  scenario.validate();
  auto report = [&](std::string_view stage, double fraction) {
    if (progress) progress(stage, fraction);
  };
  report("trajectory", 0.0);
  const Centreline centreline(scenario.road.centreline);
  const geo::Road road(
      centreline.road_spec(scenario.road.lane_widths_m, scenario.road.tunnel_height_m));
  const Trajectory trajectory(centreline, scenario.motion);

  io::Dataset dataset;
  auto& meta = dataset.meta;
  meta.origin = scenario.road.origin;
  meta.rssi_unit = scenario.channel.unit;
  output_unit_range(scenario.channel, &meta.rssi_min, &meta.rssi_max);
  meta.antennas = scenario.vehicle.antennas;
  meta.imu_lever_arm = Eigen::Vector3d::Zero();
  const auto& sensors = scenario.sensors;
  meta.imu = {sensors.imu.present, sensors.imu.rate_hz, sensors.imu.accel_noise_mps2};
  meta.wheel = {sensors.wheel.present, sensors.wheel.rate_hz, sensors.wheel.noise_mps};
  meta.compass = {sensors.compass.present, sensors.compass.rate_hz, sensors.compass.noise_rad};
  meta.rfid = {scenario.channel.present, 1.0 / scenario.channel.tx_interval_s, 0.0};
  // Format version 2 sensors (off unless the scenario asks; io::write_dataset then writes
  // version 1, as before they existed). noise_sigma in m, m (horizontal), m/s.
  meta.ranges = {sensors.ranges.present, sensors.ranges.rate_hz, sensors.ranges.noise_m};
  meta.gnss = {sensors.gnss.present, sensors.gnss.rate_hz, sensors.gnss.noise_h_m};
  meta.odometry = {sensors.odometry.present, sensors.odometry.rate_hz,
                   sensors.odometry.speed_noise_mps};
  meta.road = road.spec();
  meta.provenance = describe(scenario, seed);

  dataset.tags = site::TagDatabase(scenario_tags(scenario, road, seed));
  report("rfid", 0.05);
  SimulationSummary local;
  SimulationSummary& out = summary != nullptr ? *summary : local;
  out = SimulationSummary{};
  out.duration_s = trajectory.duration_s();
  out.tags = dataset.tags.size();
  if (scenario.channel.present) {
    dataset.rfid = simulate_rfid(trajectory, road, dataset.tags, scenario.vehicle.antennas,
                                 scenario.channel, seed, &out.rfid);
  }
  report("imu", 0.6);
  dataset.imu = simulate_imu(trajectory, sensors.imu, seed);
  report("wheel", 0.75);
  dataset.wheel = simulate_wheel(trajectory, sensors.wheel, seed);
  report("compass", 0.8);
  dataset.compass = simulate_compass(trajectory, sensors.compass, seed);
  report("ranges", 0.82);
  dataset.ranges =
      simulate_ranges(trajectory, dataset.tags, scenario.vehicle.antennas, sensors.ranges, seed);
  report("gnss", 0.83);
  dataset.gnss = simulate_gnss(trajectory, sensors.gnss, seed);
  report("odometry", 0.84);
  dataset.odometry = simulate_odometry(trajectory, sensors.odometry, seed);
  report("groundtruth", 0.85);
  const auto times = sample_times(scenario.groundtruth_rate_hz, trajectory.duration_s());
  dataset.groundtruth.reserve(times.size());
  for (const double t : times) {
    const TruthState truth = trajectory.at(t);
    dataset.groundtruth.push_back({t, truth.position_enu, truth.yaw_rad, truth.speed_mps,
                                   road.lane_at_offset(truth.offset_m)});
  }
  report("done", 1.0);
  return dataset;
}

}  // namespace tagnav::sim
