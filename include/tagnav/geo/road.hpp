#pragma once
/// \file
/// Road model: a 3-D centreline polyline (ENU metres, heights give the gradient), a width and
/// lanes. Lateral offset is measured from the centreline, positive to the LEFT of the
/// direction of travel (increasing station), like body y. Lanes are numbered 0..n-1 from the
/// RIGHT road edge to the left (docs/conventions.md). Lane boundaries are the road edges and
/// the lines between lanes: boundary 0 is the right edge, boundary n the left edge.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace tagnav::geo {

/// Declarative road description (what dataset.yaml and scenario files carry).
struct RoadSpec {
  std::vector<Eigen::Vector3d> centreline;  ///< >= 2 ENU points [m], consecutive distinct
  std::vector<double> lane_widths_m;        ///< right to left; sum = road width; >= 1 lane
  double height_m = 0.0;                    ///< tunnel ceiling height above road [m], 0 = open road
  [[nodiscard]] double width_m() const;     ///< sum of lane widths
};

/// A point expressed in road coordinates.
struct RoadCoordinates {
  double station_m = 0.0;  ///< along-track distance from the first centreline point (3-D arc length)
  double offset_m = 0.0;   ///< lateral offset, + left of travel direction
  double height_m = 0.0;   ///< height above the road surface at that station
  std::size_t segment = 0; ///< index of the centreline segment the foot point lies on
};

/// Road geometry with projection and lane look-up. Immutable after construction.
class Road {
 public:
  /// Throws tagnav::Error when the spec is invalid (< 2 points, repeated points, no lanes,
  /// non-positive lane width).
  explicit Road(RoadSpec spec);

  [[nodiscard]] const RoadSpec& spec() const noexcept { return spec_; }
  [[nodiscard]] double length_m() const noexcept;  ///< total 3-D arc length
  [[nodiscard]] double width_m() const noexcept { return spec_.width_m(); }
  [[nodiscard]] int lane_count() const noexcept { return static_cast<int>(spec_.lane_widths_m.size()); }

  /// Orthogonal projection of an ENU point onto the centreline (nearest segment foot point).
  [[nodiscard]] RoadCoordinates project(const Eigen::Vector3d& p_enu) const;
  /// ENU point at a station (clamped to [0, length]) and lateral offset, on the road surface
  /// plus `height_m` up.
  [[nodiscard]] Eigen::Vector3d point_at(double station_m, double offset_m, double height_m = 0.0) const;
  /// Unit tangent (direction of travel) at a station, 3-D.
  [[nodiscard]] Eigen::Vector3d tangent_at(double station_m) const;
  /// Heading of the tangent's horizontal part, tagnav yaw convention [rad].
  [[nodiscard]] double heading_at(double station_m) const;
  /// Gradient (rise over horizontal run) at a station.
  [[nodiscard]] double gradient_at(double station_m) const;

  /// Lateral offset of lane boundary b (0 = right edge .. lane_count() = left edge) [m].
  [[nodiscard]] double boundary_offset_m(int boundary) const;
  /// Lateral offset of the centre of lane i [m].
  [[nodiscard]] double lane_centre_offset_m(int lane) const;
  /// Lane index containing a lateral offset, or -1 when outside the road.
  [[nodiscard]] int lane_at_offset(double offset_m) const;
  /// Lane index of an ENU point (projection, then lane_at_offset).
  [[nodiscard]] int lane_at(const Eigen::Vector3d& p_enu) const;

 private:
  RoadSpec spec_;
  std::vector<double> cumulative_station_m_;  ///< station at each centreline vertex
};

}  // namespace tagnav::geo
