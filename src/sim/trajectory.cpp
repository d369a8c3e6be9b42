#include "tagnav/sim/trajectory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "tagnav/core/error.hpp"

namespace tagnav::sim {
namespace {

constexpr std::array<double, 3> kGaussNodes = {-0.7745966692414834, 0.0, 0.7745966692414834};
constexpr std::array<double, 3> kGaussWeights = {0.5555555555555556, 0.8888888888888888,
                                                 0.5555555555555556};

// Quintic smooth step S(x) = 10x^3 - 15x^4 + 6x^5 and derivatives: S', S'' vanish at both ends,
// so offset, heading and curvature of the path are continuous through a lane change.
void smooth_step(double x, double* s, double* ds, double* dds) {
  const double x2 = x * x;
  *s = x2 * x * (10.0 - 15.0 * x + 6.0 * x2);
  *ds = 30.0 * x2 * (1.0 - 2.0 * x + x2);
  *dds = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x2);
}

}  // namespace

Eigen::Matrix3d TruthState::rotation_body_to_enu() const {
  const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
  const double cp = std::cos(pitch_rad), sp = std::sin(pitch_rad);
  Eigen::Matrix3d r;
  // Columns: body x, y, z in ENU.
  r << cy * cp, -sy, -cy * sp,  //
      sy * cp, cy, -sy * sp,    //
      sp, 0.0, cp;
  return r;
}

Eigen::Vector3d TruthState::specific_force_body() const {
  return rotation_body_to_enu().transpose() *
         (acceleration_enu + Eigen::Vector3d(0.0, 0.0, kGravity));
}

Eigen::Vector3d TruthState::angular_rate_body() const {
  return {yaw_rate_radps * std::sin(pitch_rad), -pitch_rate_radps,
          yaw_rate_radps * std::cos(pitch_rad)};
}

Trajectory::Trajectory(const Centreline& centreline, MotionSpec motion)
    : centreline_(&centreline), motion_(std::move(motion)) {
  TAGNAV_CHECK(motion_.initial_speed_mps >= 0.0, "initial speed must be >= 0");
  // Speed pieces.
  double t = 0.0, v = motion_.initial_speed_mps, distance = 0.0;
  for (const auto& phase : motion_.phases) {
    TAGNAV_CHECK(phase.duration_s > 0.0, "speed phase duration must be positive");
    SpeedPiece piece{t, phase.duration_s, v, 0.0, distance, false};
    if (phase.kind != SpeedPhaseKind::kConstant) {
      TAGNAV_CHECK(phase.target_speed_mps >= 0.0, "target speed must be >= 0");
      piece.dv = phase.target_speed_mps - v;
      piece.transition = true;
    }
    speed_pieces_.push_back(piece);
    distance += phase.duration_s * (v + 0.5 * piece.dv);  // raised cosine: mean speed v0 + dv/2
    v += piece.dv;
    t += phase.duration_s;
  }
  speed_pieces_.push_back({t, std::numeric_limits<double>::infinity(), v, 0.0, distance, false});

  // Offset pieces (in horizontal distance u).
  double offset = motion_.start_offset_m;
  double previous_end = -1.0;
  for (const auto& change : motion_.lane_changes) {
    const double u0 = centreline.distance_at_station(change.start_station_m);
    const double u1 = centreline.distance_at_station(change.start_station_m + change.length_m);
    TAGNAV_CHECK(u1 > u0 && u0 >= previous_end, "lane changes must be ordered and non-overlapping");
    offset_pieces_.push_back({u0, u1 - u0, offset, change.to_offset_m});
    offset = change.to_offset_m;
    previous_end = u1;
  }

  // Path length grid sigma(u) = integral of |dP/du|.
  const double length = centreline.length_m();
  const auto cells = static_cast<std::size_t>(std::ceil(length / grid_step_m_));
  grid_sigma_.assign(1, 0.0);
  grid_sigma_.reserve(cells + 1);
  for (std::size_t k = 0; k < cells; ++k) {
    const double a = static_cast<double>(k) * grid_step_m_;
    const double b = std::min(length, a + grid_step_m_);
    const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
    double sum = 0.0;
    for (int i = 0; i < 3; ++i) sum += kGaussWeights[i] * path_metric(mid + half * kGaussNodes[i]);
    grid_sigma_.push_back(grid_sigma_.back() + sum * half);
  }
  u_start_ = centreline.distance_at_station(motion_.start_station_m);
  auto sigma_of = [&](double u) {
    const auto k = std::min(static_cast<std::size_t>(u / grid_step_m_), grid_sigma_.size() - 1);
    const double a = static_cast<double>(k) * grid_step_m_;
    double s = grid_sigma_[k];
    if (u > a) {
      const double half = 0.5 * (u - a), mid = 0.5 * (u + a);
      double sum = 0.0;
      for (int i = 0; i < 3; ++i)
        sum += kGaussWeights[i] * path_metric(mid + half * kGaussNodes[i]);
      s += sum * half;
    }
    return s;
  };
  sigma_start_ = sigma_of(u_start_);
  const double end_station =
      motion_.end_station_m < 0.0 ? centreline.station_length_m() : motion_.end_station_m;
  const double sigma_end = sigma_of(centreline.distance_at_station(end_station)) - sigma_start_;
  TAGNAV_CHECK(sigma_end > 0.0, "the end station must lie ahead of the start station");

  // Time at which the path length sigma_end is reached (distance is non-decreasing in t).
  const auto& last = speed_pieces_.back();
  double t_reach = std::numeric_limits<double>::infinity();
  if (last.distance0 >= sigma_end || last.v0 > 0.0) {
    double lo = 0.0;
    double hi =
        last.distance0 >= sigma_end ? last.t0 : last.t0 + (sigma_end - last.distance0) / last.v0;
    for (int iteration = 0; iteration < 200 && hi - lo > 1e-12; ++iteration) {
      const double mid = 0.5 * (lo + hi);
      double vm, am, dm;
      speed_at(mid, &vm, &am, &dm);
      (dm < sigma_end ? lo : hi) = mid;
    }
    t_reach = hi;
  }
  duration_s_ = motion_.duration_s > 0.0 ? std::min(motion_.duration_s, t_reach) : t_reach;
  TAGNAV_CHECK(std::isfinite(duration_s_),
               "the drive never ends: give duration_s or a final speed > 0");
}

void Trajectory::speed_at(double t, double* v, double* a, double* distance) const {
  auto it = std::upper_bound(speed_pieces_.begin(), speed_pieces_.end(), t,
                             [](double value, const SpeedPiece& p) { return value < p.t0; });
  const SpeedPiece& p = it == speed_pieces_.begin() ? *it : *(it - 1);
  const double tau = std::max(0.0, t - p.t0);
  if (!p.transition) {
    *v = p.v0;
    *a = 0.0;
    *distance = p.distance0 + p.v0 * tau;
    return;
  }
  // Raised cosine: v = v0 + dv (1 - cos(pi tau / T)) / 2, acceleration continuous and zero at
  // both ends of the phase.
  const double w = std::numbers::pi / p.duration;
  *v = p.v0 + 0.5 * p.dv * (1.0 - std::cos(w * tau));
  *a = 0.5 * p.dv * w * std::sin(w * tau);
  *distance = p.distance0 + p.v0 * tau + 0.5 * p.dv * (tau - std::sin(w * tau) / w);
}

void Trajectory::offset_at(double u, double* l, double* dl, double* ddl) const {
  *l = motion_.start_offset_m;
  *dl = 0.0;
  *ddl = 0.0;
  for (const auto& piece : offset_pieces_) {
    if (u < piece.u0) break;
    if (u >= piece.u0 + piece.length) {
      *l = piece.to;
      continue;
    }
    double s, ds, dds;
    smooth_step((u - piece.u0) / piece.length, &s, &ds, &dds);
    const double delta = piece.to - piece.from;
    *l = piece.from + delta * s;
    *dl = delta * ds / piece.length;
    *ddl = delta * dds / (piece.length * piece.length);
    break;
  }
}

double Trajectory::path_metric(double u) const {
  const CentrelinePoint c = centreline_->at(u);
  double l, dl, ddl;
  offset_at(u, &l, &dl, &ddl);
  const double along = 1.0 - l * c.curvature;
  return std::sqrt(along * along + dl * dl + c.gradient * c.gradient);
}

double Trajectory::u_at_path_length(double sigma) const {
  if (sigma <= 0.0) return 0.0;
  if (sigma >= grid_sigma_.back()) return centreline_->length_m();
  const auto it = std::upper_bound(grid_sigma_.begin(), grid_sigma_.end(), sigma);
  const auto k = static_cast<std::size_t>(it - grid_sigma_.begin()) - 1;
  const double a = static_cast<double>(k) * grid_step_m_;
  double u = a + (sigma - grid_sigma_[k]) / path_metric(a);
  // Newton on sigma(u) = sigma, with sigma(u) evaluated from the node by Gauss quadrature.
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double half = 0.5 * (u - a), mid = 0.5 * (u + a);
    double sum = 0.0;
    for (int i = 0; i < 3; ++i) sum += kGaussWeights[i] * path_metric(mid + half * kGaussNodes[i]);
    u -= (grid_sigma_[k] + sum * half - sigma) / path_metric(u);
  }
  return std::clamp(u, 0.0, centreline_->length_m());
}

TruthState Trajectory::at(double t) const {
  TruthState state;
  state.t = t;
  double v, a_t, distance;
  speed_at(std::clamp(t, 0.0, duration_s_), &v, &a_t, &distance);
  const double u = u_at_path_length(sigma_start_ + distance);
  const CentrelinePoint c = centreline_->at(u);
  double l, dl, ddl;
  offset_at(u, &l, &dl, &ddl);

  const Eigen::Vector2d tangent(std::cos(c.heading_rad), std::sin(c.heading_rad));
  const Eigen::Vector2d normal(-tangent.y(), tangent.x());
  const double kappa = c.curvature;
  // Horizontal path P_h(u) = C(u) + l(u) N(u); with dT/du = kappa N and dN/du = -kappa T:
  const Eigen::Vector2d dph = (1.0 - l * kappa) * tangent + dl * normal;
  const Eigen::Vector2d ddph = -(2.0 * dl * kappa + l * c.curvature_rate) * tangent +
                               ((1.0 - l * kappa) * kappa + ddl) * normal;
  const Eigen::Vector3d dp(dph.x(), dph.y(), c.gradient);
  const Eigen::Vector3d ddp(ddph.x(), ddph.y(), c.gradient_rate);
  const double metric = dp.norm();
  const double dmetric = dp.dot(ddp) / metric;
  // v = |dP/dt| = metric * du/dt; d2u/dt2 from dv/dt = dmetric * (du/dt)^2 + metric * d2u/dt2.
  const double du = v / metric;
  const double ddu = (a_t - dmetric * du * du) / metric;

  state.position_enu = c.position_enu;
  state.position_enu.head<2>() += l * normal;
  state.velocity_enu = dp * du;
  state.acceleration_enu = ddp * du * du + dp * ddu;
  const double horizontal = dph.norm();
  state.yaw_rad = std::atan2(dph.y(), dph.x());
  state.yaw_rate_radps = (dph.x() * ddph.y() - dph.y() * ddph.x()) / (horizontal * horizontal) * du;
  state.pitch_rad = std::atan2(c.gradient, horizontal);
  const double dhorizontal = dph.dot(ddph) / horizontal;
  state.pitch_rate_radps =
      (c.gradient_rate * horizontal - c.gradient * dhorizontal) / (metric * metric) * du;
  state.speed_mps = v;
  state.station_m = centreline_->station_at(u);
  state.offset_m = l;
  state.road_heading_rad = c.heading_rad;
  state.travelled_m = distance;
  return state;
}

}  // namespace tagnav::sim
