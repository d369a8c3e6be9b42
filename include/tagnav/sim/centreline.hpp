#pragma once
/// \file
/// Analytic road centreline for the simulator: curvature piecewise linear in horizontal arc
/// length u (straights, circular arcs and clothoid transitions), gradient piecewise linear
/// in u (parabolic vertical curves). Heading, curvature and their rates are exact, so the
/// ground truth built on it has continuous curvature and closed-form derivatives; the
/// polyline geo::RoadSpec written to the dataset is sampled from it.

#include <Eigen/Core>
#include <vector>

#include "tagnav/geo/road.hpp"

namespace tagnav::sim {

/// A piece of centreline whose curvature varies linearly with horizontal arc length:
/// straight (both 0), circular arc (both 1/R), clothoid (start != end).
struct CurvatureSegment {
  double length_m = 0.0;         ///< horizontal length [m], > 0
  double curvature_start = 0.0;  ///< [1/m], + turns left (counter-clockwise)
  double curvature_end = 0.0;    ///< [1/m]
};

/// Gradient (rise over horizontal run) at a horizontal distance from the start.
struct GradientPoint {
  double distance_m = 0.0;  ///< [m], >= 0, strictly increasing along the profile
  double gradient = 0.0;    ///< dimensionless, |g| < 0.3
};

/// Longest centreline a scenario may describe [m]: 500 km, a 5-hour drive at 100 km/h. Its
/// integration grid (one point per metre) grows with the length; fuzzing found a scenario of
/// 2.5e41 m whose cell count overflowed.
inline constexpr double kMaxCentrelineLengthM = 500e3;

/// Declarative centreline.
struct CentrelineSpec {
  Eigen::Vector3d start_enu = Eigen::Vector3d::Zero();  ///< [m]
  double start_heading_rad = 0.0;                       ///< tagnav yaw convention
  std::vector<CurvatureSegment> segments;               ///< >= 1
  /// Gradient profile, linearly interpolated and held constant beyond its ends;
  /// empty = level road.
  std::vector<GradientPoint> gradient;
};

/// Centreline geometry at one horizontal arc length.
struct CentrelinePoint {
  Eigen::Vector3d position_enu = Eigen::Vector3d::Zero();  ///< on the road surface [m]
  double heading_rad = 0.0;
  double curvature = 0.0;       ///< dpsi/du [1/m]
  double curvature_rate = 0.0;  ///< d2psi/du2 [1/m^2]
  double gradient = 0.0;        ///< dz/du
  double gradient_rate = 0.0;   ///< d2z/du2 [1/m]
};

/// Immutable analytic centreline. Positions are integrated once on a grid (3-point
/// Gauss-Legendre per cell, exact heading), then evaluated anywhere by integrating from the
/// nearest grid node: error far below a micrometre for grid steps <= 1 m.
class Centreline {
 public:
  /// Throws tagnav::InternalError on an invalid spec (the scenario parser validates first).
  explicit Centreline(CentrelineSpec spec, double grid_step_m = 0.5);

  [[nodiscard]] const CentrelineSpec& spec() const noexcept { return spec_; }
  /// Total horizontal length [m].
  [[nodiscard]] double length_m() const noexcept { return length_m_; }
  /// Geometry at horizontal arc length u, clamped to [0, length_m()].
  [[nodiscard]] CentrelinePoint at(double u) const;
  /// 3-D arc length (geo::Road station) at horizontal arc length u.
  [[nodiscard]] double station_at(double u) const;
  /// Inverse of station_at (clamped).
  [[nodiscard]] double distance_at_station(double station_m) const;
  /// Total 3-D arc length.
  [[nodiscard]] double station_length_m() const { return station_at(length_m_); }
  /// Samples the centreline as a polyline road spec (points every <= max_step_m, and
  /// tighter on curves so that the chord sag stays below 1 mm).
  [[nodiscard]] geo::RoadSpec road_spec(std::vector<double> lane_widths_m, double height_m,
                                        double max_step_m = 1.0) const;

 private:
  [[nodiscard]] double heading(double u, std::size_t segment) const;
  [[nodiscard]] std::size_t segment_index(double u) const;
  [[nodiscard]] double gradient(double u, double* rate) const;
  [[nodiscard]] double height(double u) const;

  CentrelineSpec spec_;
  double length_m_ = 0.0;
  double grid_step_m_ = 0.5;
  std::vector<double> segment_start_u_;        ///< u at the start of each segment
  std::vector<double> segment_start_heading_;  ///< heading at the start of each segment
  std::vector<Eigen::Vector2d> grid_xy_;       ///< horizontal position at grid nodes
  std::vector<double> grid_station_;           ///< 3-D arc length at grid nodes
  std::vector<double> gradient_height_;        ///< height above start at each gradient point
};

}  // namespace tagnav::sim
