#include "tagnav/geo/road_builder.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::geo {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Simpson sub-intervals per clothoid sample: error ~ step^5 * kappa'^... far below 1e-9 m.
constexpr int kSimpsonIntervals = 8;
// Steepest gradient accepted from a shape (30 %, steeper than any public road).
constexpr double kMaxGradient = 0.3;

void require_finite_positive(double value, const char* field, const char* what) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw Error("", 0, field,
                std::string(what) + " must be a finite number > 0, got " + std::to_string(value));
  }
}

void require_finite(double value, const char* field) {
  if (!std::isfinite(value))
    throw Error("", 0, field, "must be finite, got " + std::to_string(value));
}

int sample_count(double length_m, double step_m) {
  return std::max(1, static_cast<int>(std::ceil(length_m / step_m - 1e-9)));
}

}  // namespace

void RoadBuilderOptions::validate() const {
  require_finite_positive(sample_step_m, "road.sample_step_m", "sample step [m]");
}

RoadBuilder::RoadBuilder(const Eigen::Vector3d& start_enu, double heading_rad,
                         RoadBuilderOptions options)
    : options_(options), points_{start_enu}, heading_rad_(math::wrap_angle(heading_rad)) {
  options_.validate();
  if (!start_enu.allFinite()) throw Error("", 0, "road.start_enu", "must be finite");
  require_finite(heading_rad, "road.start_heading_rad");
}

RoadBuilder& RoadBuilder::straight(double length_m, double gradient) {
  require_finite_positive(length_m, "road.straight.length_m", "straight length [m]");
  require_finite(gradient, "road.gradient");
  const Eigen::Vector3d p0 = points_.back();
  const Eigen::Vector3d direction(std::cos(heading_rad_), std::sin(heading_rad_), gradient);
  const int n = sample_count(length_m, options_.sample_step_m);
  for (int i = 1; i <= n; ++i) points_.push_back(p0 + direction * (length_m * i / n));
  curvature_ = 0.0;
  plan_length_m_ += length_m;
  return *this;
}

RoadBuilder& RoadBuilder::arc(double radius_m, double turn_rad, double gradient) {
  require_finite_positive(radius_m, "road.arc.radius_m", "arc radius [m]");
  require_finite(gradient, "road.gradient");
  if (!std::isfinite(turn_rad) || turn_rad == 0.0 || std::abs(turn_rad) > kTwoPi + 1e-12) {
    throw Error("", 0, "road.arc.turn",
                "turn must be non-zero with |turn| <= 2 pi rad, got " + std::to_string(turn_rad));
  }
  const Eigen::Vector3d p0 = points_.back();
  const double side = turn_rad > 0.0 ? 1.0 : -1.0;  // centre on the left for a left turn
  const Eigen::Vector2d normal(-std::sin(heading_rad_), std::cos(heading_rad_));
  const Eigen::Vector2d centre = p0.head<2>() + side * radius_m * normal;
  const Eigen::Vector2d r0 = p0.head<2>() - centre;
  const double phi0 = std::atan2(r0.y(), r0.x());
  const double length = radius_m * std::abs(turn_rad);
  const int n = sample_count(length, options_.sample_step_m);
  for (int i = 1; i <= n; ++i) {
    const double u = static_cast<double>(i) / n;
    const double phi = phi0 + turn_rad * u;
    points_.emplace_back(centre.x() + radius_m * std::cos(phi),
                         centre.y() + radius_m * std::sin(phi), p0.z() + gradient * length * u);
  }
  heading_rad_ = math::wrap_angle(heading_rad_ + turn_rad);
  curvature_ = side / radius_m;
  plan_length_m_ += length;
  return *this;
}

RoadBuilder& RoadBuilder::clothoid(double length_m, double end_curvature_per_m, double gradient) {
  require_finite_positive(length_m, "road.clothoid.length_m", "clothoid length [m]");
  require_finite(end_curvature_per_m, "road.clothoid.end_curvature_per_m");
  require_finite(gradient, "road.gradient");
  const double psi0 = heading_rad_;
  const double k0 = curvature_;
  const double dk = (end_curvature_per_m - k0) / length_m;  // curvature rate [1/m^2]
  auto heading = [&](double s) { return psi0 + k0 * s + 0.5 * dk * s * s; };
  const Eigen::Vector3d p0 = points_.back();
  const int n = sample_count(length_m, options_.sample_step_m);
  Eigen::Vector2d p = p0.head<2>();
  for (int i = 1; i <= n; ++i) {
    const double s_a = length_m * (i - 1) / n;
    const double s_b = length_m * i / n;
    const double h = (s_b - s_a) / kSimpsonIntervals;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int j = 0; j <= kSimpsonIntervals; ++j) {
      const double weight = (j == 0 || j == kSimpsonIntervals) ? 1.0 : (j % 2 == 1 ? 4.0 : 2.0);
      const double psi = heading(s_a + j * h);
      sum += weight * Eigen::Vector2d(std::cos(psi), std::sin(psi));
    }
    p += sum * (h / 3.0);
    points_.emplace_back(p.x(), p.y(), p0.z() + gradient * s_b);
  }
  heading_rad_ = math::wrap_angle(heading(length_m));
  curvature_ = end_curvature_per_m;
  plan_length_m_ += length_m;
  return *this;
}

RoadSpec RoadBuilder::build(std::vector<double> lane_widths_m, double tunnel_height_m) const {
  if (points_.size() < 2) throw Error("", 0, "road", "no road piece was added");
  RoadSpec spec{points_, std::move(lane_widths_m), tunnel_height_m};
  const Road check(spec);  // same validation as any other road spec
  return spec;
}

RoadShape parse_road_shape(const std::string& name, const std::string& field) {
  if (name == "straight") return RoadShape::kStraight;
  if (name == "arc" || name == "curve") return RoadShape::kArc;
  if (name == "corner") return RoadShape::kCorner;
  if (name == "s_curve") return RoadShape::kSCurve;
  if (name == "straight_then_curve" || name == "comprehensive")
    return RoadShape::kStraightThenCurve;
  throw Error("", 0, field,
              "unknown road shape '" + name +
                  "', expected straight, arc (curve), corner, s_curve or straight_then_curve "
                  "(comprehensive)");
}

std::string to_string(RoadShape shape) {
  switch (shape) {
    case RoadShape::kStraight:
      return "straight";
    case RoadShape::kArc:
      return "arc";
    case RoadShape::kCorner:
      return "corner";
    case RoadShape::kSCurve:
      return "s_curve";
    case RoadShape::kStraightThenCurve:
      return "straight_then_curve";
  }
  return "straight";
}

void RoadShapeOptions::validate() const {
  sampling.validate();
  if (lane_widths_m.empty()) throw Error("", 0, "road.lane_widths_m", "needs at least one lane");
  double width = 0.0;
  for (std::size_t i = 0; i < lane_widths_m.size(); ++i) {
    if (!std::isfinite(lane_widths_m[i]) || lane_widths_m[i] <= 0.0) {
      throw Error(
          "", 0, "road.lane_widths_m[" + std::to_string(i) + "]",
          "lane width must be a finite number > 0 m, got " + std::to_string(lane_widths_m[i]));
    }
    width += lane_widths_m[i];
  }
  if (!std::isfinite(gradient) || std::abs(gradient) > kMaxGradient) {
    throw Error(
        "", 0, "road.gradient",
        "must be within [-0.3, 0.3] (rise per plan metre), got " + std::to_string(gradient));
  }
  if (!std::isfinite(tunnel_height_m) || tunnel_height_m < 0.0) {
    throw Error("", 0, "road.tunnel_height_m",
                "must be >= 0 m, got " + std::to_string(tunnel_height_m));
  }
  if (!start_enu.allFinite()) throw Error("", 0, "road.start_enu", "must be finite");
  require_finite(start_heading_rad, "road.start_heading_rad");
  if (shape == RoadShape::kStraight) {
    require_finite_positive(length_m, "road.length_m", "road length [m]");
    return;
  }
  if (!std::isfinite(entry_length_m) || entry_length_m < 0.0) {
    throw Error("", 0, "road.entry_length_m",
                "must be >= 0 m, got " + std::to_string(entry_length_m));
  }
  if (!std::isfinite(exit_length_m) || exit_length_m < 0.0) {
    throw Error("", 0, "road.exit_length_m",
                "must be >= 0 m, got " + std::to_string(exit_length_m));
  }
  require_finite_positive(radius_m, "road.radius_m", "curve radius [m]");
  if (radius_m <= 0.5 * width) {
    throw Error("", 0, "road.radius_m",
                "curve radius " + std::to_string(radius_m) +
                    " m must exceed half the road width (" + std::to_string(0.5 * width) +
                    " m), or the inner edge folds over");
  }
  const double turn = shape == RoadShape::kCorner ? 90.0 : turn_deg;
  if (!std::isfinite(turn) || turn <= 0.0 || turn > 360.0) {
    throw Error("", 0, "road.turn_deg", "must be in (0, 360] degrees, got " + std::to_string(turn));
  }
  if (!std::isfinite(transition_length_m) || transition_length_m < 0.0) {
    throw Error("", 0, "road.transition_length_m",
                "must be >= 0 m, got " + std::to_string(transition_length_m));
  }
  // Two clothoids of length L into and out of radius R turn by L / R together.
  if (transition_length_m / radius_m > math::deg_to_rad(turn) + 1e-12) {
    throw Error("", 0, "road.transition_length_m",
                "transitions of " + std::to_string(transition_length_m) +
                    " m turn more than the curve's " + std::to_string(turn) +
                    " degrees at radius " + std::to_string(radius_m) + " m");
  }
}

namespace {

// One curve of total turn `turn_rad` (+ left) at radius R, entered and left through clothoids
// of length L (when L > 0). The clothoids turn by L / (2 R) each.
void add_curve(RoadBuilder& builder, double radius_m, double turn_rad, double transition_m,
               double gradient) {
  const double side = turn_rad > 0.0 ? 1.0 : -1.0;
  const double arc_turn = std::abs(turn_rad) - transition_m / radius_m;
  if (transition_m > 0.0) builder.clothoid(transition_m, side / radius_m, gradient);
  if (arc_turn > 1e-12) builder.arc(radius_m, side * arc_turn, gradient);
  if (transition_m > 0.0) builder.clothoid(transition_m, 0.0, gradient);
}

}  // namespace

RoadSpec make_road_spec(const RoadShapeOptions& options) {
  options.validate();
  RoadBuilder builder(options.start_enu, options.start_heading_rad, options.sampling);
  const double g = options.gradient;
  const double side = options.turn_left ? 1.0 : -1.0;
  const double turn =
      math::deg_to_rad(options.shape == RoadShape::kCorner ? 90.0 : options.turn_deg);
  const double L = options.transition_length_m;
  switch (options.shape) {
    case RoadShape::kStraight:
      builder.straight(options.length_m, g);
      break;
    case RoadShape::kArc:
    case RoadShape::kCorner:
      if (options.entry_length_m > 0.0) builder.straight(options.entry_length_m, g);
      add_curve(builder, options.radius_m, side * turn, L, g);
      if (options.exit_length_m > 0.0) builder.straight(options.exit_length_m, g);
      break;
    case RoadShape::kSCurve:
      if (options.entry_length_m > 0.0) builder.straight(options.entry_length_m, g);
      add_curve(builder, options.radius_m, side * turn, L, g);
      add_curve(builder, options.radius_m, -side * turn, L, g);
      if (options.exit_length_m > 0.0) builder.straight(options.exit_length_m, g);
      break;
    case RoadShape::kStraightThenCurve:
      if (options.entry_length_m > 0.0) builder.straight(options.entry_length_m, g);
      add_curve(builder, options.radius_m, side * turn, L, g);
      break;
  }
  return builder.build(options.lane_widths_m, options.tunnel_height_m);
}

RoadSpec make_straight_road(double length_m, std::vector<double> lane_widths_m, double gradient,
                            double sample_step_m) {
  RoadBuilder builder(Eigen::Vector3d::Zero(), 0.0, RoadBuilderOptions{sample_step_m});
  builder.straight(length_m, gradient);
  return builder.build(std::move(lane_widths_m));
}

RoadSpec make_arc_road(double radius_m, double turn_rad, std::vector<double> lane_widths_m,
                       double gradient, double sample_step_m) {
  RoadBuilder builder(Eigen::Vector3d::Zero(), 0.0, RoadBuilderOptions{sample_step_m});
  builder.arc(radius_m, turn_rad, gradient);
  return builder.build(std::move(lane_widths_m));
}

}  // namespace tagnav::geo
