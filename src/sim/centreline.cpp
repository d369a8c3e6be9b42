#include "tagnav/sim/centreline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>

#include "tagnav/core/error.hpp"

namespace tagnav::sim {
namespace {

// 3-point Gauss-Legendre on [-1, 1]: exact for polynomials of degree <= 5.
constexpr std::array<double, 3> kGaussNodes = {-0.7745966692414834, 0.0, 0.7745966692414834};
constexpr std::array<double, 3> kGaussWeights = {0.5555555555555556, 0.8888888888888888,
                                                 0.5555555555555556};

template <class F>
auto gauss3(double a, double b, F&& f) {
  // Evaluate into the value type: Eigen expressions of temporaries must not be kept.
  using Value = std::decay_t<decltype(f(a))>;
  const double half = 0.5 * (b - a);
  const double mid = 0.5 * (a + b);
  Value sum = f(mid + half * kGaussNodes[0]) * kGaussWeights[0];
  sum += f(mid + half * kGaussNodes[1]) * kGaussWeights[1];
  sum += f(mid + half * kGaussNodes[2]) * kGaussWeights[2];
  return Value(sum * half);
}

constexpr double kMaxChordSagM = 1e-3;  // road_spec: polyline within 1 mm of the curve

}  // namespace

Centreline::Centreline(CentrelineSpec spec, double grid_step_m)
    : spec_(std::move(spec)), grid_step_m_(grid_step_m) {
  TAGNAV_CHECK(!spec_.segments.empty(), "centreline needs at least one segment");
  TAGNAV_CHECK(grid_step_m_ > 0.0, "grid step must be positive");
  double u = 0.0;
  double psi = spec_.start_heading_rad;
  for (const auto& segment : spec_.segments) {
    TAGNAV_CHECK(segment.length_m > 0.0 && std::isfinite(segment.length_m),
                 "segment length must be positive");
    segment_start_u_.push_back(u);
    segment_start_heading_.push_back(psi);
    psi += segment.length_m * 0.5 * (segment.curvature_start + segment.curvature_end);
    u += segment.length_m;
  }
  length_m_ = u;
  TAGNAV_CHECK(length_m_ <= kMaxCentrelineLengthM, "centreline longer than 500 km");
  for (std::size_t i = 1; i < spec_.gradient.size(); ++i) {
    TAGNAV_CHECK(spec_.gradient[i].distance_m > spec_.gradient[i - 1].distance_m,
                 "gradient profile must be strictly increasing in distance");
  }
  gradient_height_.resize(spec_.gradient.size(), 0.0);
  if (!spec_.gradient.empty()) {
    gradient_height_[0] = spec_.gradient[0].gradient * spec_.gradient[0].distance_m;
    for (std::size_t i = 1; i < spec_.gradient.size(); ++i) {
      const double run = spec_.gradient[i].distance_m - spec_.gradient[i - 1].distance_m;
      gradient_height_[i] =
          gradient_height_[i - 1] +
          0.5 * (spec_.gradient[i].gradient + spec_.gradient[i - 1].gradient) * run;
    }
  }

  const auto cells = static_cast<std::size_t>(std::ceil(length_m_ / grid_step_m_));
  grid_xy_.reserve(cells + 1);
  grid_station_.reserve(cells + 1);
  Eigen::Vector2d xy = spec_.start_enu.head<2>();
  double station = 0.0;
  grid_xy_.push_back(xy);
  grid_station_.push_back(station);
  for (std::size_t k = 0; k < cells; ++k) {
    const double a = static_cast<double>(k) * grid_step_m_;
    const double b = std::min(length_m_, a + grid_step_m_);
    xy += gauss3(a, b, [&](double s) {
      const double h = heading(s, segment_index(s));
      return Eigen::Vector2d(std::cos(h), std::sin(h));
    });
    station += gauss3(a, b, [&](double s) {
      const double g = gradient(s, nullptr);
      return std::sqrt(1.0 + g * g);
    });
    grid_xy_.push_back(xy);
    grid_station_.push_back(station);
  }
}

std::size_t Centreline::segment_index(double u) const {
  const auto it = std::upper_bound(segment_start_u_.begin(), segment_start_u_.end(), u);
  return it == segment_start_u_.begin()
             ? 0
             : static_cast<std::size_t>(it - segment_start_u_.begin()) - 1;
}

double Centreline::heading(double u, std::size_t segment) const {
  const auto& seg = spec_.segments[segment];
  const double d = u - segment_start_u_[segment];
  const double rate = (seg.curvature_end - seg.curvature_start) / seg.length_m;
  return segment_start_heading_[segment] + seg.curvature_start * d + 0.5 * rate * d * d;
}

double Centreline::gradient(double u, double* rate) const {
  if (rate != nullptr) *rate = 0.0;
  const auto& profile = spec_.gradient;
  if (profile.empty()) return 0.0;
  if (u <= profile.front().distance_m) return profile.front().gradient;
  if (u >= profile.back().distance_m) return profile.back().gradient;
  const auto it =
      std::upper_bound(profile.begin(), profile.end(), u,
                       [](double value, const GradientPoint& p) { return value < p.distance_m; });
  const auto& hi = *it;
  const auto& lo = *(it - 1);
  const double slope = (hi.gradient - lo.gradient) / (hi.distance_m - lo.distance_m);
  if (rate != nullptr) *rate = slope;
  return lo.gradient + slope * (u - lo.distance_m);
}

double Centreline::height(double u) const {
  const auto& profile = spec_.gradient;
  double z = spec_.start_enu.z();
  if (profile.empty()) return z;
  if (u <= profile.front().distance_m) return z + profile.front().gradient * u;
  if (u >= profile.back().distance_m) {
    return z + gradient_height_.back() + profile.back().gradient * (u - profile.back().distance_m);
  }
  const auto it =
      std::upper_bound(profile.begin(), profile.end(), u,
                       [](double value, const GradientPoint& p) { return value < p.distance_m; });
  const auto i = static_cast<std::size_t>(it - profile.begin()) - 1;
  const double d = u - profile[i].distance_m;
  const double slope = (profile[i + 1].gradient - profile[i].gradient) /
                       (profile[i + 1].distance_m - profile[i].distance_m);
  return z + gradient_height_[i] + profile[i].gradient * d + 0.5 * slope * d * d;
}

CentrelinePoint Centreline::at(double u) const {
  u = std::clamp(u, 0.0, length_m_);
  const auto k = std::min(static_cast<std::size_t>(u / grid_step_m_), grid_xy_.size() - 1);
  const double u_k = static_cast<double>(k) * grid_step_m_;
  Eigen::Vector2d xy = grid_xy_[k];
  if (u > u_k) {
    xy += gauss3(u_k, u, [&](double s) {
      const double h = heading(s, segment_index(s));
      return Eigen::Vector2d(std::cos(h), std::sin(h));
    });
  }
  CentrelinePoint point;
  const std::size_t segment = segment_index(u);
  const auto& seg = spec_.segments[segment];
  const double d = u - segment_start_u_[segment];
  point.heading_rad = heading(u, segment);
  point.curvature_rate = (seg.curvature_end - seg.curvature_start) / seg.length_m;
  point.curvature = seg.curvature_start + point.curvature_rate * d;
  point.gradient = gradient(u, &point.gradient_rate);
  point.position_enu = Eigen::Vector3d(xy.x(), xy.y(), height(u));
  return point;
}

double Centreline::station_at(double u) const {
  u = std::clamp(u, 0.0, length_m_);
  const auto k = std::min(static_cast<std::size_t>(u / grid_step_m_), grid_station_.size() - 1);
  const double u_k = static_cast<double>(k) * grid_step_m_;
  double station = grid_station_[k];
  if (u > u_k) {
    station += gauss3(u_k, u, [&](double s) {
      const double g = gradient(s, nullptr);
      return std::sqrt(1.0 + g * g);
    });
  }
  return station;
}

double Centreline::distance_at_station(double station_m) const {
  if (station_m <= 0.0) return 0.0;
  if (station_m >= grid_station_.back()) return length_m_;
  const auto it = std::upper_bound(grid_station_.begin(), grid_station_.end(), station_m);
  const auto k = static_cast<std::size_t>(it - grid_station_.begin()) - 1;
  double u = static_cast<double>(k) * grid_step_m_;
  // Newton on station_at(u) = station_m; d station / du = sqrt(1 + g^2) >= 1, so it converges
  // in two steps from the grid node.
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double g = gradient(u, nullptr);
    u -= (station_at(u) - station_m) / std::sqrt(1.0 + g * g);
  }
  return std::clamp(u, 0.0, length_m_);
}

geo::RoadSpec Centreline::road_spec(std::vector<double> lane_widths_m, double height_m,
                                    double max_step_m) const {
  geo::RoadSpec road;
  road.lane_widths_m = std::move(lane_widths_m);
  road.height_m = height_m;
  double u = 0.0;
  road.centreline.push_back(at(0.0).position_enu);
  while (u < length_m_) {
    // Chord sag of an arc of radius R over a chord c is c^2 / (8 R): keep it below 1 mm.
    const double kappa =
        std::max(std::abs(at(u).curvature), std::abs(at(u + max_step_m).curvature));
    double step = max_step_m;
    if (kappa > 0.0) step = std::min(step, std::sqrt(8.0 * kMaxChordSagM / kappa));
    u = std::min(length_m_, u + step);
    if (length_m_ - u < 0.1 * step) u = length_m_;  // no sliver segment at the end
    road.centreline.push_back(at(u).position_enu);
  }
  return road;
}

}  // namespace tagnav::sim
