#pragma once
/// \file
/// Trajectory exports for other tools (SPEC §2.3): TUM trajectory format
/// (`t x y z qx qy qz qw`, read by evo and the TUM RGB-D tools) and GeoJSON (WGS-84, through
/// the dataset's geodetic origin) for map viewers. CSV stays the primary format.

#include <iosfwd>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/geo/local_frame.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::report {

/// One pose of a TUM file: ENU position and yaw (the orientation is a pure rotation about z).
struct TumPose {
  double t = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw = 0.0;  ///< [rad]
};

/// Poses of estimates. Yaw: the estimate's yaw; else the heading of its velocity when it has
/// one of at least 0.1 m/s; else the heading towards the next estimate (TUM needs an
/// orientation; evo's position metrics ignore it).
[[nodiscard]] std::vector<TumPose> tum_poses(const std::vector<estimators::Estimate>& estimates);
[[nodiscard]] std::vector<TumPose> tum_poses(const std::vector<io::GroundTruthRecord>& truth);

/// Writes `t x y z qx qy qz qw` lines with a '#' header comment; numbers round-trip exactly.
void write_tum(std::ostream& out, const std::vector<TumPose>& poses);
/// Reads a TUM file (for round trips and imports); throws tagnav::Error with line on bad rows.
[[nodiscard]] std::vector<TumPose> read_tum(std::istream& in, const std::string& source_name);

/// GeoJSON FeatureCollection: one LineString of the trajectory ([lon, lat, h]) and one Point
/// per epoch with properties t, lane (and lane_prob). `name` goes into the properties.
void write_geojson(std::ostream& out, const std::vector<estimators::Estimate>& estimates,
                   const geo::LocalFrame& frame, const std::string& name);

}  // namespace tagnav::report
