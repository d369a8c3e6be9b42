// One T eq. (2)-(5) solution: virtual tag positions (eq. (2)), the pair-wise points (eq. (3))
// and their dynamic weighting (eq. (4)) per antenna, and the vehicle centre (eq. (5)).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "tagnav/estimators/togashi.hpp"
#include "togashi_detail.hpp"

namespace tagnav::estimators {
namespace {

// The horizontal covariance of C' from the spread of its antenna fixes (docs/methods/togashi.md,
// "Uncertainty"): the scatter of the antenna estimates X'_r about the fitted body
// (centre + R(yaw) b_r), per coordinate with n - 1.5 degrees of freedom (2n coordinates, 3
// fitted parameters). It is not divided by n: the antennas share tags, receptions and the
// eq. (2) velocity, so their errors are correlated and the centre is taken to err like one
// antenna (dividing by n, independent antennas, gave a 95 % coverage of 0.22-0.84 on the
// presets, tuning seeds 101-103).
Eigen::Matrix2d fix_covariance(const std::vector<Eigen::Vector3d>& antennas,
                               const std::vector<Eigen::Vector3d>& arms,
                               const Eigen::Vector3d& centre, double yaw) {
  // Two antennas fit the body exactly in the plane of the pair (n - 1.5 = 0.5): the scatter is
  // then a lower bound, kept as it is.
  constexpr double kMinDegreesOfFreedom = 0.5;
  const double n = static_cast<double>(antennas.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (std::size_t r = 0; r < antennas.size(); ++r) {
    const Eigen::Vector2d residual =
        (antennas[r] - centre - togashi::detail::rotate_z(yaw, arms[r])).head<2>();
    scatter += residual * residual.transpose();
  }
  return scatter / std::max(n - 1.5, kMinDegreesOfFreedom);
}

}  // namespace

TogashiEstimator::FixSolution TogashiEstimator::solve_fix(double t, double window, bool tracking,
                                                          const Motion& motion,
                                                          TogashiEpoch& epoch) const {
  const std::size_t antenna_count = lever_arms_.size();
  FixSolution solution;
  // Per antenna: virtual tag positions (T eq. (2)) and what the track fit needs.
  struct Signal {
    Eigen::Vector3d position;        ///< virtual tag position P_h
    double distance;                 ///< d_h
    double log_distance;             ///< ln d_h
    double reception_t;              ///< s_h
    Eigen::Vector3d compensation;    ///< displacement added to Q_h
    Eigen::Vector3d level_position;  ///< IMU P_a(s_h), zero without IMU
  };
  std::vector<std::vector<Signal>> signals(antenna_count);
  std::size_t in_window = 0;
  bool all_have_imu = true;
  const double yaw_level_now = tracking ? imu_.yaw_level(t) : 0.0;  // once per epoch
  const bool rotate_arms = tracking && options_.lever_arm_rotation;
  std::vector<Eigen::Vector3d> arm_now(rotate_arms ? antenna_count : 0);
  for (std::size_t r = 0; r < arm_now.size(); ++r)
    arm_now[r] = togashi::detail::rotate_z(motion.yaw_offset + yaw_level_now, lever_arms_[r]);
  // One packet is received by several antennas at the same s_h (receptions are in time
  // order): the IMU quantities at s_h are computed once per distinct reception time.
  struct AtReceptionTime {
    double t = std::numeric_limits<double>::quiet_NaN();
    bool covered = false;
    Eigen::Vector3d centre_displacement = Eigen::Vector3d::Zero();  ///< v(s_h, t_n)
    ImuDisplacement::LevelIntegrals level;                          ///< V_a, P_a at s_h
    double cos_yaw = 1.0;                                           ///< ENU yaw at s_h
    double sin_yaw = 0.0;
  } at;
  bool have_epoch_integrals = false;  // at t_n and t_ref, once the first reception needs them
  ImuDisplacement::LevelIntegrals at_epoch;
  ImuDisplacement::LevelIntegrals at_ref;
  // Receptions are in time order: start at the first one inside (t - window, t].
  const auto first =
      std::upper_bound(receptions_.begin(), receptions_.end(), t - window,
                       [](double time, const Reception& reception) { return time < reception.t; });
  for (auto it = first; it != receptions_.end() && it->t <= t; ++it) {
    const Reception& reception = *it;
    ++in_window;
    if (!(reception.t == at.t)) {
      at.t = reception.t;
      at.covered = imu_.covers(reception.t, t);
      at.level = at.covered ? imu_.level_integrals(reception.t) : ImuDisplacement::LevelIntegrals{};
      if (tracking && at.covered) {
        // T eq. (2) moves the tag with the car: the tag keeps the offset it had from the
        // antenna at reception, P_h = Q_h + (x(t_n) - x(s_h)). The paper writes
        // Q_h - v(s_h, t_n); with v(t_{n-1}, t_n) the forward displacement in eq. (7), that
        // sign only holds if v in eq. (2) points backwards in time (docs/methods/togashi.md,
        // "Errata").
        // covers(s_h, t_n) and the track's covers(t_ref, t_n) cover all three times.
        if (!have_epoch_integrals) {
          at_epoch = imu_.level_integrals(t);
          at_ref = imu_.level_integrals(motion.t_ref);
          have_epoch_integrals = true;
        }
        at.centre_displacement = ImuDisplacement::displacement_from(
            at.level, at_epoch, at_ref, reception.t, t, motion.velocity_ref, motion.yaw_offset);
        if (rotate_arms) {
          const double yaw_then = motion.yaw_offset + imu_.yaw_level(reception.t);
          at.cos_yaw = std::cos(yaw_then);
          at.sin_yaw = std::sin(yaw_then);
        }
      }
    }
    const bool covered = at.covered;
    if ((options_.require_imu || tracking) && !covered) continue;
    if (options_.distance_cutoff_m > 0.0 && reception.distance_m > options_.distance_cutoff_m) {
      ++epoch.beyond_cutoff;  // T Fig. 10
      continue;
    }
    Eigen::Vector3d displacement = Eigen::Vector3d::Zero();
    if (tracking) {
      displacement = at.centre_displacement;
      if (rotate_arms) {
        // Each antenna's own displacement in a turn: (R(psi(t_n)) - R(psi(s_h))) b_r.
        const auto antenna = static_cast<std::size_t>(reception.antenna);
        const Eigen::Vector3d& arm = lever_arms_[antenna];
        const Eigen::Vector3d arm_then(at.cos_yaw * arm.x() - at.sin_yaw * arm.y(),
                                       at.sin_yaw * arm.x() + at.cos_yaw * arm.y(), arm.z());
        displacement += arm_now[antenna] - arm_then;
      }
    }
    all_have_imu = all_have_imu && covered;
    signals[static_cast<std::size_t>(reception.antenna)].push_back(
        Signal{reception.tag_enu + displacement, reception.distance_m, reception.log_distance,
               reception.t, displacement, at.level.position});
  }
  if (in_window == 0) {
    solution.reason = "no_signals";
    return solution;
  }

  // Per antenna: eq. (3) for every pair, eq. (4) over the pairs.
  std::vector<Eigen::Vector3d> points;
  std::vector<double> log_products;
  std::vector<std::pair<std::size_t, std::size_t>> pair_signals;
  std::vector<double> weights;
  std::vector<Eigen::Vector3d> valid_antennas;
  std::vector<Eigen::Vector3d> valid_arms;
  Eigen::Vector3d compensation_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d level_position_sum = Eigen::Vector3d::Zero();
  double reception_t_sum = 0.0;
  double earliest_reception_t = t;
  int signals_used = 0;
  for (std::size_t r = 0; r < antenna_count; ++r) {
    const std::vector<Signal>& mine = signals[r];
    epoch.signals_per_antenna[r] = static_cast<int>(mine.size());
    if (mine.size() < 2) continue;
    points.clear();
    log_products.clear();
    pair_signals.clear();
    for (std::size_t a = 0; a < mine.size(); ++a) {
      for (std::size_t b = a + 1; b < mine.size(); ++b) {
        const togashi::PairPoint pair =
            togashi::pairwise_point(mine[a].position, mine[a].distance, mine[b].position,
                                    mine[b].distance, options_.min_tag_separation_m);
        if (pair.status != togashi::PairStatus::kOk) {
          ++epoch.pairs_rejected;
          continue;
        }
        points.push_back(pair.point);
        log_products.push_back(mine[a].log_distance + mine[b].log_distance);
        pair_signals.emplace_back(a, b);
      }
    }
    epoch.pairs += points.size();
    if (points.empty()) continue;
    const togashi::WeightingResult weighted =
        togashi::dynamic_weighting(points, log_products, options_.weighting, &weights);
    if (!weighted.valid || !weighted.point.allFinite()) continue;
    epoch.antenna_valid[r] = true;
    epoch.antenna_enu[r] = weighted.point;
    epoch.max_exponent_reached = std::max(epoch.max_exponent_reached, weighted.exponent);
    valid_antennas.push_back(weighted.point);
    valid_arms.push_back(lever_arms_[r]);
    signals_used += static_cast<int>(mine.size());
    // Z moves with a common shift of its two tags, so X' moves with the weighted mean shift.
    for (std::size_t i = 0; i < weights.size(); ++i) {
      const Signal& sa = mine[pair_signals[i].first];
      const Signal& sb = mine[pair_signals[i].second];
      compensation_sum += weights[i] * 0.5 * (sa.compensation + sb.compensation);
      level_position_sum += weights[i] * 0.5 * (sa.level_position + sb.level_position);
      reception_t_sum += weights[i] * 0.5 * (sa.reception_t + sb.reception_t);
    }
    for (const Signal& signal : mine)
      earliest_reception_t = std::min(earliest_reception_t, signal.reception_t);
  }

  const std::size_t required =
      options_.min_antennas == 0 ? antenna_count : static_cast<std::size_t>(options_.min_antennas);
  if (valid_antennas.size() < required || valid_antennas.size() < 2) {
    const bool any_pair =
        std::any_of(epoch.signals_per_antenna.begin(), epoch.signals_per_antenna.end(),
                    [](int count) { return count >= 2; });
    solution.reason = any_pair ? "antennas_without_position" : "too_few_signals";
    return solution;
  }

  // T eq. (5): vehicle centre; the rigid fit always gives the yaw for the track.
  const togashi::CentreResult rigid = togashi::centre_from_rigid_fit(valid_antennas, valid_arms);
  const togashi::CentreResult centre =
      options_.centre_method == TogashiCentreMethod::kRigidFit
          ? rigid
          : togashi::centre_from_antenna_pairs(valid_antennas, valid_arms);
  if (!centre.valid || !rigid.valid || !centre.centre.allFinite()) {
    solution.reason = "degenerate_antenna_geometry";
    return solution;
  }

  const double antennas_used = static_cast<double>(valid_antennas.size());
  TrackFix& track_fix = solution.track_fix;
  track_fix.t = t;
  track_fix.has_imu = all_have_imu && imu_.covers(earliest_reception_t, t);
  track_fix.uncompensated_enu = centre.centre - compensation_sum / antennas_used;
  track_fix.mean_reception_t = reception_t_sum / antennas_used;
  track_fix.mean_level_position = level_position_sum / antennas_used;
  track_fix.earliest_reception_t = earliest_reception_t;
  track_fix.yaw = rigid.yaw;
  track_fix.compensated = tracking;
  solution.ok = true;
  solution.centre = centre.centre;
  solution.yaw = centre.yaw;
  solution.signals_used = signals_used;
  solution.covariance = fix_covariance(valid_antennas, valid_arms, centre.centre, rigid.yaw);
  if (tracking) {
    // Eq. (2) moved each reception by the velocity in use over its age: a velocity error dv
    // moves the fix by dv times the weighted mean age.
    const double age = t - track_fix.mean_reception_t;
    solution.covariance += age * age * motion.velocity_covariance;
  }
  return solution;
}

}  // namespace tagnav::estimators
