#pragma once
/// \file
/// Road model: a 3-D centreline polyline (ENU metres, heights give the gradient), a width and
/// lanes. Lateral offset is measured from the centreline, positive to the LEFT of the
/// direction of travel (increasing station), like body y. Lanes are numbered 0..n-1 from the
/// RIGHT road edge to the left (docs/conventions.md). Lane boundaries are the road edges and
/// the lines between lanes: boundary 0 is the right edge, boundary n the left edge. The
/// centreline is the geometric centre of the road: boundary 0 lies at offset -width/2.
///
/// Road coordinates (docs/road-and-tags.md):
///  - station: 3-D arc length along the centreline polyline from its first point [m];
///  - offset: HORIZONTAL lateral distance from the centreline, + left [m];
///  - height: VERTICAL (plumb) distance above the road surface at that station [m].
/// The road surface has no cross-slope: it is the ruled surface c(s) + o n(s), n horizontal.
/// point_at() and project() are exact inverses for |offset| below the local radius of
/// curvature (the projection is "normal-interpolated": the horizontal left normal is
/// interpolated linearly between vertex normals inside each segment, so station is a
/// continuous function of position and a circle sampled on its arc projects radially).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tagnav::geo {

/// Declarative road description (what dataset.yaml and scenario files carry).
struct RoadSpec {
  std::vector<Eigen::Vector3d> centreline;  ///< >= 2 ENU points [m], consecutive distinct in plan
  std::vector<double> lane_widths_m;        ///< right to left; sum = road width; >= 1 lane
  double height_m = 0.0;                    ///< tunnel ceiling height above road [m], 0 = open road
  [[nodiscard]] double width_m() const;     ///< sum of lane widths [m]
};

/// A point expressed in road coordinates.
struct RoadCoordinates {
  double station_m =
      0.0;  ///< along-track distance from the first centreline point (3-D arc length);
            ///< < 0 before the start, > length after the end (end segments extended)
  double offset_m = 0.0;    ///< horizontal lateral offset, + left of travel direction
  double height_m = 0.0;    ///< vertical height above the road surface at that station
  std::size_t segment = 0;  ///< index of the centreline segment the foot point lies on
};

/// Road geometry with projection and lane look-up. Immutable after construction; all const
/// member functions are thread-safe.
class Road {
 public:
  /// Throws tagnav::Error naming the field when the spec is invalid: < 2 points, non-finite
  /// coordinates, consecutive points closer than 1 mm in plan (vertical segments have no
  /// heading), a turn of 90 degrees or more between consecutive segments, no lanes,
  /// non-positive or non-finite lane width, negative tunnel height.
  explicit Road(RoadSpec spec);

  [[nodiscard]] const RoadSpec& spec() const noexcept { return spec_; }
  [[nodiscard]] double length_m() const noexcept;  ///< total 3-D arc length [m]
  [[nodiscard]] double width_m() const noexcept { return spec_.width_m(); }
  [[nodiscard]] int lane_count() const noexcept {
    return static_cast<int>(spec_.lane_widths_m.size());
  }
  [[nodiscard]] std::size_t segment_count() const noexcept { return spec_.centreline.size() - 1; }

  /// Projection of an ENU point onto the centreline: the foot point on the segment whose
  /// normal-interpolated fan contains the point, nearest in 3-D when several do (roads that
  /// pass over themselves). Points before the first / after the last vertex project onto the
  /// extended ends (station < 0 or > length): straight lines along the end tangent. The end
  /// tangent of a sampled curve (neighbouring turn < 5 deg) extrapolates the circle through
  /// the three end points; a coarser polyline keeps its end chord. Cost: a grid look-up of
  /// nearby segments, O(1) for points within a few cells of the road (~3 us on a 2 838-segment
  /// road, docs/performance.md); for points more than 8 cells outside its bounding box, a ring
  /// search of the grid from the box's nearest cell (O(distance / cell) look-ups along a
  /// straight road, not O(segments)), with the same result as project_linear().
  [[nodiscard]] RoadCoordinates project(const Eigen::Vector3d& p_enu) const;
  /// The same projection by a linear scan over every segment, O(segment_count()): the
  /// reference project() is tested against (equal results for points far from the road).
  [[nodiscard]] RoadCoordinates project_linear(const Eigen::Vector3d& p_enu) const;
  /// ENU point at a station and lateral offset, `height_m` vertically above the road surface.
  /// Stations outside [0, length] follow the extended ends (so that point_at inverts project
  /// everywhere).
  [[nodiscard]] Eigen::Vector3d point_at(double station_m, double offset_m,
                                         double height_m = 0.0) const;
  /// Unit tangent (direction of travel) at a station, 3-D: the interpolated horizontal
  /// direction raised by the segment gradient.
  [[nodiscard]] Eigen::Vector3d tangent_at(double station_m) const;
  /// Unit horizontal left normal at a station (direction of + offset).
  [[nodiscard]] Eigen::Vector3d normal_at(double station_m) const;
  /// Heading of the tangent's horizontal part, tagnav yaw convention (from east, CCW) [rad],
  /// wrapped to (-pi, pi]. Continuous along the road (interpolated between vertices).
  [[nodiscard]] double heading_at(double station_m) const;
  /// Gradient (rise over horizontal run, dimensionless) at a station; piecewise constant.
  [[nodiscard]] double gradient_at(double station_m) const;
  /// Signed horizontal curvature at a station [1/m], + for a left (CCW) turn: heading change
  /// per metre of horizontal run along the segment containing the station.
  [[nodiscard]] double curvature_at(double station_m) const;
  /// Station of centreline vertex i [m], i in [0, segment_count()].
  [[nodiscard]] double vertex_station_m(std::size_t vertex) const;

  /// Lateral offset of lane boundary b (0 = right edge .. lane_count() = left edge) [m].
  /// Throws tagnav::InternalError for b outside [0, lane_count()].
  [[nodiscard]] double boundary_offset_m(int boundary) const;
  /// Lateral offset of the centre of lane i [m]. Throws InternalError for i outside the road.
  [[nodiscard]] double lane_centre_offset_m(int lane) const;
  /// Lane index containing a lateral offset, or -1 when outside the road. Lanes are half-open
  /// [right boundary, left boundary) except the leftmost, which also contains the left edge.
  [[nodiscard]] int lane_at_offset(double offset_m) const;
  /// Whether the horizontal position of p lies within `margin_m` of the bounding box of the
  /// centreline: a cheap test that rules out points far from the road before project(),
  /// which answers them with a linear scan. A point outside is farther than margin_m from
  /// every centreline point.
  [[nodiscard]] bool near_centreline_box(const Eigen::Vector3d& p_enu, double margin_m) const;
  /// Lane index of an ENU point (projection, then lane_at_offset); -1 when the point lies
  /// outside the road laterally or before the start / after the end of the road.
  [[nodiscard]] int lane_at(const Eigen::Vector3d& p_enu) const;

 private:
  [[nodiscard]] std::size_t segment_at(double station_m) const;
  /// Foot parameter t of p on `segment` under the normal-interpolated projection, false when
  /// p is outside the segment's fan. distance_sq = squared 3-D distance to the foot point.
  [[nodiscard]] bool fan_foot(std::size_t segment, const Eigen::Vector3d& p_enu, double& t,
                              double& distance_sq) const;
  [[nodiscard]] bool nearest_fan_foot_linear(const Eigen::Vector3d& p_enu, std::size_t& segment,
                                             double& t) const;
  /// The nearest fan foot for a point outside the grid's margin: rings of cells around the
  /// box cell nearest to p, stopped when p's distance to every cell not yet visited exceeds
  /// the best foot's (ties to the lower segment index, as the linear scan).
  [[nodiscard]] bool nearest_fan_foot_outside(const Eigen::Vector3d& p_enu, std::size_t& segment,
                                              double& t) const;
  /// Plain nearest point of the polyline (p outside every fan).
  void nearest_polyline_point(const Eigen::Vector3d& p_enu, std::size_t& segment, double& t) const;
  [[nodiscard]] RoadCoordinates coordinates_on(std::size_t segment, double t,
                                               const Eigen::Vector3d& p_enu) const;
  /// Centreline point at parameter t of a segment; t < 0 / t > 1 on the extended end segments.
  [[nodiscard]] Eigen::Vector3d foot_point(std::size_t segment, double t) const;
  [[nodiscard]] Eigen::Vector2d interpolated_normal(std::size_t segment, double t) const;
  void build_grid();

  RoadSpec spec_;
  std::vector<double> cumulative_station_m_;    ///< station at each centreline vertex
  std::vector<double> plan_length_m_;           ///< horizontal length of each segment
  std::vector<Eigen::Vector2d> vertex_normal_;  ///< unit horizontal left normal at each vertex
  std::vector<double> boundary_offset_m_;       ///< lane boundary offsets, right to left

  // Uniform plan grid over the segments' bounding boxes (sparse, sorted by cell key).
  double cell_m_ = 1.0;
  Eigen::Vector2d grid_min_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d grid_max_ = Eigen::Vector2d::Zero();
  std::vector<std::uint64_t> cell_keys_;      ///< sorted unique keys of non-empty cells
  std::vector<std::uint32_t> cell_begin_;     ///< CSR offsets into cell_segments_
  std::vector<std::uint32_t> cell_segments_;  ///< segment indices per cell
};

}  // namespace tagnav::geo
