// The velocity and heading behind T eq. (2)'s displacement and eq. (7): the track fit of the
// recent fixes, the IMU-propagated velocity, and the re-compensation of the bootstrap fixes.
// docs/methods/togashi.md, "Displacement".
#include <cmath>
#include <cstddef>
#include <vector>

#include "tagnav/estimators/togashi.hpp"
#include "togashi_detail.hpp"

namespace tagnav::estimators {

bool TogashiEstimator::estimate_motion(double t, Motion& motion, int min_fixes) const {
  // "Velocity at the start of the interval from the filtered track": a fix made from
  // receptions at times s is, before compensation, the weighted mixture of where the antennas
  // were at those times. With U_k the uncompensated fix, T_k the weighted mean reception time
  // and P_k the weighted mean IMU level-frame position P_a(s), a least-squares fit of
  //   U_k - Rz(psi0) [P_k - P_a(t_ref) - V_a(t_ref) (T_k - t_ref)] = p_ref + v_ref (T_k - t_ref)
  // over the recent fixes gives v_ref at t_ref (the latest fix), psi0 being the circular mean
  // of (fix yaw - IMU level-frame yaw). docs/methods/togashi.md, "Displacement".
  std::vector<const TrackFix*> fixes;
  int compensated = 0;
  for (const TrackFix& fix : track_) {
    if (fix.has_imu && fix.t >= t - options_.track_window_s && fix.t < t &&
        imu_.covers(fix.earliest_reception_t, t)) {
      fixes.push_back(&fix);
      compensated += fix.compensated ? 1 : 0;
    }
  }
  if (options_.track_compensated_only && compensated >= options_.track_min_fixes) {
    // Bootstrap fixes lag and their rigid-fit yaw errs by tens of degrees (smeared receptions):
    // once enough compensated fixes exist they alone give v_ref and psi0.
    std::erase_if(fixes, [](const TrackFix* fix) { return !fix->compensated; });
  }
  if (static_cast<int>(fixes.size()) < min_fixes) return false;
  double sin_sum = 0.0;
  double cos_sum = 0.0;
  for (const TrackFix* fix : fixes) {
    const double offset = fix->yaw - imu_.yaw_level(fix->t);
    sin_sum += std::sin(offset);
    cos_sum += std::cos(offset);
  }
  motion.yaw_offset = std::atan2(sin_sum, cos_sum);
  motion.t_ref = fixes.back()->t;
  const ImuDisplacement::LevelIntegrals at_ref = imu_.level_integrals(motion.t_ref);
  const auto track_point = [&](const TrackFix& fix, double tau) -> Eigen::Vector3d {
    const Eigen::Vector3d accel_part =
        fix.mean_level_position - at_ref.position - at_ref.velocity * tau;
    return fix.uncompensated_enu - togashi::detail::rotate_z(motion.yaw_offset, accel_part);
  };
  double sum_tau = 0.0;
  double sum_tau2 = 0.0;
  Eigen::Vector3d sum_y = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_tau_y = Eigen::Vector3d::Zero();
  for (const TrackFix* fix : fixes) {
    const double tau = fix->mean_reception_t - motion.t_ref;
    const Eigen::Vector3d y = track_point(*fix, tau);
    sum_tau += tau;
    sum_tau2 += tau * tau;
    sum_y += y;
    sum_tau_y += tau * y;
  }
  const double n = static_cast<double>(fixes.size());
  const double determinant = n * sum_tau2 - sum_tau * sum_tau;
  // Mean reception times must spread (here >= ~1 ms); else the slope is undetermined.
  constexpr double kMinTimeSpread = 1e-6;
  if (!(determinant > kMinTimeSpread * n * n)) return false;
  motion.velocity_ref = (n * sum_tau_y - sum_tau * sum_y) / determinant;
  if (!motion.velocity_ref.allFinite()) return false;
  // Covariance of the slope: the residual scatter s^2 of the fit (n - 2 degrees of freedom)
  // times n / determinant, the textbook variance of a least-squares slope. With two fixes
  // the line is exact and says nothing about its own error (zero).
  motion.velocity_covariance.setZero();
  if (fixes.size() > 2) {
    const Eigen::Vector3d intercept = (sum_y - motion.velocity_ref * sum_tau) / n;
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (const TrackFix* fix : fixes) {
      const double tau = fix->mean_reception_t - motion.t_ref;
      const Eigen::Vector2d residual =
          (track_point(*fix, tau) - intercept - motion.velocity_ref * tau).head<2>();
      scatter += residual * residual.transpose();
    }
    motion.velocity_covariance = scatter / (n - 2.0) * (n / determinant);
  }
  return true;
}

Eigen::Vector3d TogashiEstimator::motion_displacement(double s, double t,
                                                      const Motion& motion) const {
  return imu_.displacement(s, t, motion.velocity_ref, motion.t_ref, motion.yaw_offset);
}

bool TogashiEstimator::propagate_velocity(double t, bool have_track, Motion& motion) {
  // T SIII: "The displacements are estimated from the integration of the acceleration data
  // ... transformed ... using the gyro sensor data and direction of gravity." The velocity is
  // carried from epoch to epoch by the level-frame acceleration integral (rotated to ENU by
  // the yaw offset psi0); the track fit, whose velocity is only as good as a few metre-level
  // fixes, corrects it slowly (complementary blend). docs/methods/togashi.md, "Displacement".
  const bool carried =
      have_velocity_ && t - velocity_t_ <= options_.max_blend_gap_s && imu_.covers(velocity_t_, t);
  if (!carried) {
    have_velocity_ = false;
    velocity_corrections_ = 0;
    if (!have_track) return false;
  }
  const double yaw_offset = have_track ? motion.yaw_offset : velocity_yaw_offset_;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  if (carried) {
    velocity = velocity_enu_ +
               togashi::detail::rotate_z(yaw_offset, imu_.velocity_change_level(velocity_t_, t));
  }
  if (have_track) {
    const Eigen::Vector3d track_velocity =
        motion.velocity_ref +
        togashi::detail::rotate_z(motion.yaw_offset, imu_.velocity_change_level(motion.t_ref, t));
    // Gain 1/(k+1) first (the running mean of the corrections, so the first one sets the
    // velocity and early ones are not discounted), then the fading memory 1 - exp(-dt/tau).
    const double fading = 1.0 - std::exp(-(t - velocity_t_) / options_.velocity_time_constant_s);
    const double gain =
        carried ? std::max(1.0 / static_cast<double>(velocity_corrections_ + 1), fading) : 1.0;
    velocity += gain * (track_velocity - velocity);
    ++velocity_corrections_;
  }
  if (!velocity.allFinite()) {
    have_velocity_ = false;
    velocity_corrections_ = 0;
    return false;
  }
  have_velocity_ = true;
  velocity_t_ = t;
  velocity_enu_ = velocity;
  velocity_yaw_offset_ = yaw_offset;
  motion.velocity_ref = velocity;
  motion.t_ref = t;
  motion.yaw_offset = yaw_offset;
  // The carried velocity's error is not tracked (no filter): `motion` keeps the covariance of
  // this epoch's track fit as its measure (zero at an epoch without a fit).
  return true;
}

int TogashiEstimator::recompensate_bootstrap_fixes(double t, Motion& motion,
                                                   double& last_change_m) {
  // The first track is fitted on bootstrap fixes (receptions uncompensated, smeared over the
  // bootstrap window): its velocity errs by ~1.5 m/s sideways on T's drives, and eq. (2) turns
  // that into metres for 3 s old receptions. Solve those epochs again with eq. (2) and the
  // track's velocity over the full reception window, refit, and repeat to the fixed point
  // v -> fixes -> track -> v. Only data up to t is used (the epochs are older than t).
  last_change_m = 0.0;
  std::vector<std::size_t> targets;
  for (std::size_t k = 0; k < track_.size(); ++k) {
    if (!track_[k].compensated && !track_[k].recompensation_tried) targets.push_back(k);
  }
  if (targets.empty()) return 0;
  const double window = options_.reception_window_s;
  // Convergence measure: eq. (2)'s displacement over the window changes, to first order, by
  // window x the change of the velocity at t.
  const auto velocity_at = [&](const Motion& m) -> Eigen::Vector3d {
    Eigen::Vector3d v = m.velocity_ref + togashi::detail::rotate_z(
                                             m.yaw_offset, imu_.velocity_change_level(m.t_ref, t));
    return v;
  };
  const std::vector<TrackFix> original = [&] {
    std::vector<TrackFix> copy;
    for (const std::size_t k : targets) copy.push_back(track_[k]);
    return copy;
  }();
  int iterations = 0;
  bool converged = false;
  while (iterations < options_.recompensation_max_iterations && !converged) {
    ++iterations;
    bool any_solved = false;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      TogashiEpoch scratch;
      scratch.signals_per_antenna.assign(lever_arms_.size(), 0);
      scratch.antenna_valid.assign(lever_arms_.size(), false);
      scratch.antenna_enu.assign(lever_arms_.size(), Eigen::Vector3d::Zero());
      const FixSolution solution = solve_fix(original[i].t, window, true, motion, scratch);
      if (solution.ok && solution.track_fix.has_imu) {
        track_[targets[i]] = solution.track_fix;
        any_solved = true;
      } else {
        track_[targets[i]] = original[i];
      }
    }
    Motion next;
    if (!any_solved || !estimate_motion(t, next, options_.track_min_fixes)) {
      // Keep the bootstrap fixes and the motion fitted on them (the fit run_epoch made from
      // these same fixes, so it exists).
      for (std::size_t i = 0; i < targets.size(); ++i) track_[targets[i]] = original[i];
      Motion bootstrap_motion;
      if (estimate_motion(t, bootstrap_motion, options_.track_min_fixes)) motion = bootstrap_motion;
      break;
    }
    last_change_m = window * (velocity_at(next) - velocity_at(motion)).head<2>().norm();
    motion = next;
    converged = last_change_m < options_.recompensation_tolerance_m;
  }
  for (const std::size_t k : targets) track_[k].recompensation_tried = true;
  return iterations;
}

}  // namespace tagnav::estimators
