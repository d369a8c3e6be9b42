#pragma once
/// \file
/// Ground-truth vehicle motion: the path is the centreline plus a lateral offset profile
/// (lane changes as quintic smooth steps, C2, so the path curvature stays continuous), and the
/// speed along the path follows a profile of phases (constant, or raised-cosine transitions
/// whose acceleration is continuous). Position, velocity, acceleration, yaw, pitch and their
/// rates are closed-form functions of time (derivatives of the analytic path), which is what
/// makes the IMU specific force and angular rate exact.

#include <Eigen/Core>
#include <vector>

#include "tagnav/sim/centreline.hpp"

namespace tagnav::sim {

/// Kind of a speed phase.
enum class SpeedPhaseKind {
  kConstant,    ///< hold the current speed for duration_s
  kAccelerate,  ///< raised-cosine transition up to target_speed_mps over duration_s
  kDecelerate,  ///< raised-cosine transition down to target_speed_mps over duration_s
};

/// One phase of the speed profile. The last phase's final speed is held afterwards.
struct SpeedPhase {
  SpeedPhaseKind kind = SpeedPhaseKind::kConstant;
  double duration_s = 0.0;        ///< > 0
  double target_speed_mps = 0.0;  ///< accelerate/decelerate only, >= 0
};

/// A lateral move of the vehicle path (lane change) as a quintic smooth step in station.
struct LaneChange {
  double start_station_m = 0.0;  ///< where the move starts (geo::Road station) [m]
  double length_m = 0.0;         ///< along-track length of the move [m], > 0
  double to_offset_m = 0.0;      ///< lateral offset reached at the end (+ left) [m]
};

/// The motion of one drive.
struct MotionSpec {
  double start_station_m = 0.0;          ///< [m]
  double start_offset_m = 0.0;           ///< lateral offset at the start (+ left) [m]
  double initial_speed_mps = 0.0;        ///< [m/s], >= 0
  std::vector<SpeedPhase> phases;        ///< in order; may be empty (constant initial speed)
  std::vector<LaneChange> lane_changes;  ///< sorted by start, non-overlapping
  double end_station_m = -1.0;  ///< stop when the vehicle centre reaches it; < 0 = road end
  double duration_s = 0.0;      ///< stop after this time; 0 = run until end_station_m
};

/// Ground truth at one instant. Frames per docs/conventions.md; body has zero roll.
struct TruthState {
  double t = 0.0;  ///< [s]
  Eigen::Vector3d position_enu =
      Eigen::Vector3d::Zero();  ///< vehicle centre on the road surface [m]
  Eigen::Vector3d velocity_enu = Eigen::Vector3d::Zero();      ///< [m/s]
  Eigen::Vector3d acceleration_enu = Eigen::Vector3d::Zero();  ///< [m/s^2]
  double yaw_rad = 0.0;                                        ///< heading of body x, from east CCW
  double yaw_rate_radps = 0.0;                                 ///< d yaw / dt
  double pitch_rad = 0.0;  ///< nose-up positive (path tangent elevation)
  double pitch_rate_radps = 0.0;
  double speed_mps = 0.0;         ///< |velocity|
  double station_m = 0.0;         ///< centreline station of the foot point (geo::Road)
  double offset_m = 0.0;          ///< lateral offset (+ left)
  double road_heading_rad = 0.0;  ///< heading of the centreline at station_m
  double travelled_m = 0.0;       ///< path length driven since t = 0

  /// Rotation body -> ENU: Rz(yaw) * Ry(-pitch) (body x forward, y left, z up; zero roll).
  [[nodiscard]] Eigen::Matrix3d rotation_body_to_enu() const;
  /// Specific force in body axes, f = R^T (a - g), g = (0, 0, -kGravity) [m/s^2].
  [[nodiscard]] Eigen::Vector3d specific_force_body() const;
  /// Angular rate in body axes: (yaw_rate sin(pitch), -pitch_rate, yaw_rate cos(pitch)) [rad/s].
  [[nodiscard]] Eigen::Vector3d angular_rate_body() const;
};

/// Standard gravity [m/s^2] used by the simulator (and to be assumed by estimators).
inline constexpr double kGravity = 9.80665;

/// Closed-form ground truth of one drive over an analytic centreline.
class Trajectory {
 public:
  /// `centreline` must outlive the trajectory. Throws tagnav::InternalError on an
  /// inconsistent spec (the scenario parser reports user errors before this).
  Trajectory(const Centreline& centreline, MotionSpec motion);

  /// Duration of the drive [s] (end station reached or duration_s).
  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }
  /// Truth at time t in [0, duration_s()].
  [[nodiscard]] TruthState at(double t) const;
  /// Lateral offset of the path and its first two derivatives with respect to horizontal
  /// centreline distance u.
  void offset_at(double u, double* l, double* dl, double* ddl) const;

 private:
  struct SpeedPiece {
    double t0, duration, v0, dv, distance0;
    bool transition;
  };
  struct OffsetPiece {
    double u0, length, from, to;
  };
  void speed_at(double t, double* v, double* a, double* distance) const;
  [[nodiscard]] double path_metric(double u) const;  // |dP/du|
  [[nodiscard]] double u_at_path_length(double sigma) const;

  const Centreline* centreline_;
  MotionSpec motion_;
  std::vector<SpeedPiece> speed_pieces_;
  std::vector<OffsetPiece> offset_pieces_;
  double grid_step_m_ = 0.5;
  std::vector<double> grid_sigma_;  ///< path length from u = 0 at grid nodes
  double u_start_ = 0.0;
  double sigma_start_ = 0.0;
  double duration_s_ = 0.0;
};

}  // namespace tagnav::sim
