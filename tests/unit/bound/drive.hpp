#pragma once
// Synthetic drives for the bound tests: a straight road along +x, tags on both edges,
// readings of every tag within range at every antenna at a fixed period.

#include <cmath>
#include <vector>

#include "tagnav/io/dataset.hpp"

namespace tagnav::bound::testing {

struct DriveSpec {
  double speed_mps = 10.0;
  double duration_s = 10.0;
  double start_x_m = 0.0;
  double yaw_rad = 0.0;
  double tag_spacing_m = 4.0;
  double tag_offset_m = 3.0;  ///< tags at y = +-offset
  double tags_from_m = -20.0;
  double tags_to_m = 140.0;
  double range_m = 15.0;
  double reading_period_s = 0.5;
  double truth_rate_hz = 100.0;
  double imu_rate_hz = 100.0;
  double antenna_height_m = 0.5;
  double wheel_rate_hz = 0.0;    ///< 0 = no wheel.csv
  double compass_rate_hz = 0.0;  ///< 0 = no compass.csv
  std::vector<Eigen::Vector3d> antennas{
      {1.5, 0.7, 0.5}, {1.5, -0.7, 0.5}, {-1.5, 0.7, 0.5}, {-1.5, -0.7, 0.5}};
};

inline Eigen::Vector3d position_at(const DriveSpec& spec, double t) {
  const double s = spec.start_x_m + spec.speed_mps * t;
  return {s * std::cos(spec.yaw_rad), s * std::sin(spec.yaw_rad), 0.0};
}

inline io::Dataset make_drive(const DriveSpec& spec) {
  io::Dataset d;
  d.meta.antennas = spec.antennas;
  std::vector<site::Tag> tags;
  io::TagId id = 1;
  const double c = std::cos(spec.yaw_rad), s = std::sin(spec.yaw_rad);
  for (double x = spec.tags_from_m; x <= spec.tags_to_m + 1e-9; x += spec.tag_spacing_m) {
    for (const double y : {-spec.tag_offset_m, spec.tag_offset_m}) {
      site::Tag tag;
      tag.id = id++;
      tag.position_enu = {c * x - s * y, s * x + c * y, 0.0};
      tags.push_back(tag);
    }
  }
  d.tags = site::TagDatabase(tags);
  const auto n_truth = static_cast<int>(std::round(spec.duration_s * spec.truth_rate_hz));
  for (int k = 0; k <= n_truth; ++k) {
    const double t = k / spec.truth_rate_hz;
    io::GroundTruthRecord g;
    g.t = t;
    g.position = position_at(spec, t);
    g.yaw = spec.yaw_rad;
    g.speed = spec.speed_mps;
    g.lane = 0;
    d.groundtruth.push_back(g);
  }
  const auto n_imu = static_cast<int>(std::round(spec.duration_s * spec.imu_rate_hz));
  for (int k = 0; k <= n_imu; ++k) {
    io::ImuRecord r;
    r.t = k / spec.imu_rate_hz;
    r.accel = {0.0, 0.0, 9.80665};
    d.imu.push_back(r);
  }
  if (spec.wheel_rate_hz > 0.0) {
    const auto n = static_cast<int>(std::round(spec.duration_s * spec.wheel_rate_hz));
    for (int k = 0; k <= n; ++k) d.wheel.push_back({k / spec.wheel_rate_hz, spec.speed_mps});
  }
  if (spec.compass_rate_hz > 0.0) {
    const auto n = static_cast<int>(std::round(spec.duration_s * spec.compass_rate_hz));
    for (int k = 0; k <= n; ++k) d.compass.push_back({k / spec.compass_rate_hz, spec.yaw_rad});
  }
  const auto n_readings = static_cast<int>(std::floor(spec.duration_s / spec.reading_period_s));
  for (int k = 1; k <= n_readings; ++k) {
    const double t = k * spec.reading_period_s;
    const Eigen::Vector3d p = position_at(spec, t);
    for (std::size_t a = 0; a < spec.antennas.size(); ++a) {
      for (const auto& tag : tags) {
        if ((tag.position_enu - p).norm() > spec.range_m) continue;
        d.rfid.push_back({t, static_cast<int>(a), tag.id, -70.0});
      }
    }
  }
  return d;
}

}  // namespace tagnav::bound::testing
