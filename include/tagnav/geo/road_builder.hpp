#pragma once
/// \file
/// Builders of densely sampled road centrelines for the simulator and tests: straight pieces,
/// constant-radius arcs and clothoids (curvature linear in arc length), each with its own
/// gradient, chained head to tail with continuous position and heading. Piece lengths are
/// PLAN (horizontal) lengths; the road's station is the 3-D arc length (docs/road-and-tags.md).
/// Arc vertices lie exactly on the circle; clothoid vertices come from Simpson integration of
/// the heading (error < 1e-9 m per sample at the default step).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tagnav/geo/road.hpp"

namespace tagnav::geo {

/// Options of RoadBuilder.
struct RoadBuilderOptions {
  double sample_step_m = 0.5;  ///< max plan distance between centreline vertices [m], > 0.
                               ///< Chord error of an arc of radius R is step^2 / (8 R).
  /// Throws tagnav::Error naming the option when out of range.
  void validate() const;
};

/// Chains road pieces from a start pose. Each call appends vertices; build() returns the spec.
class RoadBuilder {
 public:
  /// Start at `start_enu` [m] heading `heading_rad` (from east, CCW), curvature 0.
  explicit RoadBuilder(const Eigen::Vector3d& start_enu = Eigen::Vector3d::Zero(),
                       double heading_rad = 0.0, RoadBuilderOptions options = {});

  /// Straight piece of plan length `length_m` > 0 rising `gradient` (dz per plan metre).
  RoadBuilder& straight(double length_m, double gradient = 0.0);
  /// Constant-radius arc, radius_m > 0, turning `turn_rad` (+ left / CCW, - right), |turn| in
  /// (0, 2 pi].
  RoadBuilder& arc(double radius_m, double turn_rad, double gradient = 0.0);
  /// Clothoid of plan length `length_m` > 0 whose curvature goes linearly from the current
  /// curvature (end of the previous piece) to `end_curvature_per_m` [1/m, + left].
  RoadBuilder& clothoid(double length_m, double end_curvature_per_m, double gradient = 0.0);

  /// The current end point, heading [rad] and curvature [1/m].
  [[nodiscard]] const Eigen::Vector3d& end_point() const noexcept { return points_.back(); }
  [[nodiscard]] double end_heading_rad() const noexcept { return heading_rad_; }
  [[nodiscard]] double end_curvature_per_m() const noexcept { return curvature_; }
  /// Sum of the plan lengths of the pieces so far [m].
  [[nodiscard]] double plan_length_m() const noexcept { return plan_length_m_; }

  /// The spec with these lanes (right to left) and tunnel height; throws tagnav::Error when
  /// no piece was added or the lanes are invalid (through Road's validation rules).
  [[nodiscard]] RoadSpec build(std::vector<double> lane_widths_m,
                               double tunnel_height_m = 0.0) const;

 private:
  RoadBuilderOptions options_;
  std::vector<Eigen::Vector3d> points_;
  double heading_rad_ = 0.0;
  double curvature_ = 0.0;
  double plan_length_m_ = 0.0;
};

/// Shapes of the paper courses (SPEC §3): T main street (curves), T backstreet (straight +
/// 90 degree corner), S straight tunnel and S comprehensive tunnel (straight + curve, S Fig. 8).
enum class RoadShape {
  kStraight,  ///< straight of `length_m`
  kArc,       ///< `entry_length_m` straight, arc of `radius_m` turning `turn_deg`, `exit_length_m`
              ///< straight
  kCorner,    ///< as kArc with a 90 degree turn (turn_deg ignored)
  kSCurve,    ///< entry straight, arc turning turn_deg, arc turning -turn_deg, exit straight
  kStraightThenCurve,  ///< `entry_length_m` straight then an arc turning turn_deg (S
                       ///< "comprehensive")
};

/// Parses "straight", "arc", "corner", "s_curve", "straight_then_curve"; throws tagnav::Error
/// naming `field` otherwise.
[[nodiscard]] RoadShape parse_road_shape(const std::string& name,
                                         const std::string& field = "road.shape");
[[nodiscard]] std::string to_string(RoadShape shape);

/// A parametric road for scenario files.
struct RoadShapeOptions {
  RoadShape shape = RoadShape::kStraight;
  double length_m = 100.0;       ///< kStraight: plan length [m], > 0
  double entry_length_m = 20.0;  ///< straight before the first curve [m], >= 0
  double exit_length_m =
      20.0;                ///< straight after the last curve [m], >= 0 (not kStraightThenCurve)
  double radius_m = 30.0;  ///< curve radius [m], > 0 and > half the road width
  double turn_deg = 90.0;  ///< turn of each curve [deg], (0, 360]
  bool turn_left = true;   ///< direction of the (first) curve
  double transition_length_m =
      0.0;                ///< clothoid in/out of each arc [m], >= 0; 0 = curvature steps.
                          ///< Each arc keeps its total turn: needs length/radius <= turn.
  double gradient = 0.0;  ///< rise per plan metre over the whole road, |g| <= 0.3
  std::vector<double> lane_widths_m{3.5};               ///< right to left, each > 0 [m]
  double tunnel_height_m = 0.0;                         ///< 0 = open road [m]
  Eigen::Vector3d start_enu = Eigen::Vector3d::Zero();  ///< first centreline point [m]
  double start_heading_rad = 0.0;  ///< initial direction of travel, from east CCW [rad]
  RoadBuilderOptions sampling;     ///< vertex spacing
  /// Throws tagnav::Error naming the broken option.
  void validate() const;
};

/// Builds the centreline of a parametric road. Throws tagnav::Error (validate()).
[[nodiscard]] RoadSpec make_road_spec(const RoadShapeOptions& options);

/// Convenience: straight road of plan length `length_m` heading east from the origin.
[[nodiscard]] RoadSpec make_straight_road(double length_m, std::vector<double> lane_widths_m,
                                          double gradient = 0.0, double sample_step_m = 0.5);
/// Convenience: a single arc from the origin heading east, centre at (0, +R) for a left turn.
[[nodiscard]] RoadSpec make_arc_road(double radius_m, double turn_rad,
                                     std::vector<double> lane_widths_m, double gradient = 0.0,
                                     double sample_step_m = 0.5);

}  // namespace tagnav::geo
