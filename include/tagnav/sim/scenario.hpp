#pragma once
/// \file
/// Scenario files (YAML, docs/scenarios.md): road/tunnel geometry, tag layouts, vehicle and
/// antennas, motion, RF channel and sensors, seed. The parser is strict: unknown keys,
/// wrong types and out-of-range values are tagnav::Error naming the file, the YAML line and
/// the field.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/io/dataset.hpp"
#include "tagnav/sim/centreline.hpp"
#include "tagnav/sim/channel.hpp"
#include "tagnav/sim/sensors.hpp"
#include "tagnav/sim/trajectory.hpp"
#include "tagnav/site/layout.hpp"

namespace tagnav::sim {

/// Road or tunnel of a scenario.
struct RoadScenario {
  CentrelineSpec centreline;
  std::vector<double> lane_widths_m{3.5};  ///< right to left [m]
  double tunnel_height_m = 0.0;            ///< 0 = open road [m]
  std::optional<io::GeodeticOrigin> origin;
};

/// One tag layout; a scenario may combine several (ids must not collide).
struct TagLayoutScenario {
  enum class Kind { kBoundaries, kWalls, kClustered, kExplicit };
  Kind kind = Kind::kBoundaries;
  site::BoundaryLayoutOptions boundaries;
  site::WallLayoutOptions walls;
  site::ClusterLayoutOptions clustered;
  std::vector<site::Tag> explicit_tags;  ///< kExplicit: ENU positions
};

/// Vehicle body and antennas (T Table IV: 1.5 m x 3.5 m).
struct VehicleScenario {
  double length_m = 3.5;                  ///< [m], > 0
  double width_m = 1.5;                   ///< [m], > 0
  double height_m = 1.5;                  ///< [m], > 0
  std::vector<Eigen::Vector3d> antennas;  ///< lever arms, body frame, z above the road [m]
};

/// A whole scenario.
struct Scenario {
  std::string name;
  std::string description;
  std::string source;      ///< file it was read from ("" when built in code)
  std::uint64_t seed = 1;  ///< default seed (overridden by simulate(..., seed))
  RoadScenario road;
  std::vector<TagLayoutScenario> tags;
  VehicleScenario vehicle;
  MotionSpec motion;
  ChannelOptions channel;
  SensorOptions sensors;
  double groundtruth_rate_hz = 100.0;  ///< ground-truth rows per second, > 0
  /// Validates the parts a code-built scenario can get wrong (throws tagnav::Error).
  void validate() const;
};

/// Antenna presets of a car length x width with antennas at height_m: "corners4" (T Table IV
/// note a: one at each corner), "corners_midsides8" (note b: corners and the middle of each
/// side, i.e. front, rear, left and right), "centre" (S: one reader antenna on the roof).
/// Throws tagnav::Error(field "vehicle.antennas") for an unknown name.
[[nodiscard]] std::vector<Eigen::Vector3d> antenna_preset(const std::string& name, double length_m,
                                                          double width_m, double height_m);

/// Reads a scenario file. Throws tagnav::Error with file, line and field on any problem.
[[nodiscard]] Scenario load_scenario(const std::string& path);
/// Parses scenario YAML text; `source_name` is used in error messages.
[[nodiscard]] Scenario parse_scenario(const std::string& yaml_text, const std::string& source_name);

}  // namespace tagnav::sim
