#pragma once
/// \file
/// The geometric pieces of Togashi's method (T = Togashi, Borcea, Yamada, "Lane recognition
/// for moving vehicles using multiple on-car RFID receiver antennas"), as free functions so
/// that each equation can be tested on its own and reused:
///  - the pair-wise position of one antenna from two received signals (T eq. (3));
///  - the iterative dynamic weighting of the pair-wise positions (T eq. (4));
///  - the vehicle centre from the antenna estimates (T eq. (5), Fig. 4) and the all-antenna
///    least-squares rigid fit that also yields yaw;
///  - the dead-reckoning blend of successive fixes (T eq. (6)-(7)).
/// Everything is 3-D ENU metres unless a name says otherwise (docs/methods/togashi.md).

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <vector>

namespace tagnav::estimators::togashi {

// ---------------------------------------------------------------------------------------------
// T eq. (3): pair-wise position
// ---------------------------------------------------------------------------------------------

/// Outcome of one pair-wise computation.
enum class PairStatus {
  kOk,               ///< `point` is valid
  kCoincidentTags,   ///< |P_b - P_a| below the minimum separation: the tag line is undefined
  kInvalidDistance,  ///< a distance was not finite or negative
};

/// The point Z where the radical plane of the spheres (P_a, d_a), (P_b, d_b) crosses the line
/// P_aP_b (T eq. (3), Fig. 3). In the plane of Fig. 3 the radical plane is the line AB through
/// the two circle intersections; it is defined even when the circles do not intersect.
struct PairPoint {
  PairStatus status = PairStatus::kOk;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< Z, ENU [m] (valid when status == kOk)
  double x_m = 0.0;       ///< signed distance of Z from P_a along P_a->P_b [m]
  double length_m = 0.0;  ///< L = |P_b - P_a| [m]
  bool internal = false;  ///< 0 <= x <= L: internal dividing point (Fig. 3a), else external (3b)
  bool circles_intersect = false;  ///< |d_a - d_b| <= L <= d_a + d_b (informative only)
};

/// Default minimum tag separation [m] below which a pair is rejected as coincident: two
/// virtual tag positions closer than this carry no direction (1 mm is far below any tag
/// spacing, 0.25 m in T Tab. IV, and far above double round-off at road scales).
inline constexpr double kDefaultMinTagSeparationM = 1e-3;

/// T eq. (3) in the unified form x = (d_a^2 - d_b^2 + L^2) / (2L), Z = P_a + x (P_b - P_a)/L.
/// `d_a`, `d_b` >= 0 [m] (estimated distances from the antenna to the tags at virtual positions
/// `p_a`, `p_b`). Never throws; degenerate input is reported in `status`.
[[nodiscard]] PairPoint pairwise_point(const Eigen::Vector3d& p_a, double d_a,
                                       const Eigen::Vector3d& p_b, double d_b,
                                       double min_separation_m = kDefaultMinTagSeparationM);

// ---------------------------------------------------------------------------------------------
// T eq. (4): dynamic weighting
// ---------------------------------------------------------------------------------------------

/// Options of the iterative dynamic weighting (T eq. (4), Tab. I lines 9-15).
struct WeightingOptions {
  /// Convergence threshold epsilon [m] on |X'(m) - X'(m-1)|; > 0. The paper gives no value.
  double epsilon_m = 0.01;
  /// Largest exponent m tried (iteration cap); >= 1. Reaching it is reported, not an error.
  int max_exponent = 200;
  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
};

/// Result of the dynamic weighting.
struct WeightingResult {
  bool valid = false;                               ///< false when there was no input point
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< X'(m) at the exponent reached [m]
  int exponent = 0;                                 ///< the m of `point`
  bool converged = false;    ///< |X'(m) - X'(m-1)| < epsilon reached before the cap
  double last_step_m = 0.0;  ///< |X'(m) - X'(m-1)| at the end [m]
};

/// Normalised weights w_i(m) proportional to (d_a,i d_b,i)^(-m) (T eq. (4)), computed from
/// the log-products l_i = ln(d_a,i d_b,i) in the log domain (log-sum-exp: shifted by the
/// smallest l_i) so they neither overflow nor underflow for any m >= 0. Sum to 1.
/// `log_distance_products` must be finite; empty input gives an empty result.
[[nodiscard]] std::vector<double> dynamic_weights(std::span<const double> log_distance_products,
                                                  double exponent);

/// X'(m) = sum_i w_i(m) Z_i for m = 0, 1, 2, ... until |X'(m) - X'(m-1)| < epsilon or the cap
/// (T eq. (4)). `points` are the pair-wise positions Z_i, `log_distance_products` their
/// l_i = ln(d_a,i d_b,i) (same length, finite; checked). Cost O(|Z| * m) multiplications: the
/// weight of each pair is updated by one factor exp(l_min - l_i) per step. When
/// `final_weights` is given it receives the normalised weights w_i of the returned X'(m).
[[nodiscard]] WeightingResult dynamic_weighting(std::span<const Eigen::Vector3d> points,
                                                std::span<const double> log_distance_products,
                                                const WeightingOptions& options,
                                                std::vector<double>* final_weights = nullptr);

// ---------------------------------------------------------------------------------------------
// T eq. (5): vehicle centre from the antenna estimates
// ---------------------------------------------------------------------------------------------

/// A vehicle pose from antenna estimates.
struct CentreResult {
  bool valid = false;  ///< false when fewer than two usable antennas / pairs
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< vehicle centre (body origin), ENU [m]
  double yaw = 0.0;               ///< body x from east, CCW [rad], wrapped to (-pi, pi]
  std::size_t pairs_used = 0;     ///< antenna pairs that produced a candidate (eq. (5) mean)
  std::size_t pairs_skipped = 0;  ///< pairs without horizontal baseline (body or estimate)
};

/// Minimum horizontal baseline [m] of an antenna pair for it to define a yaw: below this the
/// direction of the pair is numerically meaningless (1 mm, far below any lever-arm spacing).
inline constexpr double kMinBaselineM = 1e-3;

/// T eq. (5) with Fig. 4: for every antenna pair (i, j) the candidate N_ij is the body origin
/// mapped by the rigid (yaw + translation) 2-point least-squares alignment of the body-frame
/// lever arms (b_i, b_j) onto the estimates (X'_i, X'_j): yaw from the horizontal directions of
/// b_j - b_i and X'_j - X'_i, translation matching the pair mid-points; the centre is the mean
/// of the candidates and the yaw the circular mean of the pair yaws. The height is the mean of
/// X'_i,z - b_i,z (the body is taken as level, see docs/methods/togashi.md).
/// `antennas_enu[k]` estimates the antenna with lever arm `lever_arms_body[k]` (same length).
[[nodiscard]] CentreResult centre_from_antenna_pairs(
    std::span<const Eigen::Vector3d> antennas_enu,
    std::span<const Eigen::Vector3d> lever_arms_body);

/// All-antenna least-squares rigid fit in the horizontal plane (2-D Umeyama/Kabsch without
/// scale, closed form): yaw = atan2(sum b~ x e~, sum b~ . e~) over centred horizontal vectors,
/// centre = mean(X') - R(yaw) mean(b). Height as in centre_from_antenna_pairs.
[[nodiscard]] CentreResult centre_from_rigid_fit(std::span<const Eigen::Vector3d> antennas_enu,
                                                 std::span<const Eigen::Vector3d> lever_arms_body);

/// A full 3-D rigid transform p_enu = R_body_to_enu p_body + t.
struct RigidTransform3 {
  bool valid = false;  ///< false when fewer than 3 non-collinear points
  Eigen::Matrix3d R_body_to_enu = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< = body origin in ENU [m]
};

/// 3-D least-squares rigid fit (Kabsch/Umeyama without scale, SVD with reflection guard) of
/// `body_points` onto `enu_points` (same length >= 3, not collinear). Offered for datasets
/// whose antenna heights are observable; the estimator uses the horizontal fit by default.
[[nodiscard]] RigidTransform3 rigid_fit_3d(std::span<const Eigen::Vector3d> enu_points,
                                           std::span<const Eigen::Vector3d> body_points);

// ---------------------------------------------------------------------------------------------
// T eq. (6)-(7): dead-reckoning blend
// ---------------------------------------------------------------------------------------------

/// C''(t_n) = (C'(t_n) + C''(t_{n-1}) + v(t_{n-1}, t_n)) / 2 (T eq. (7)); eq. (6) is the first
/// epoch, C''(t_0) = C'(t_0), handled by the caller.
[[nodiscard]] inline Eigen::Vector3d blend_with_dead_reckoning(
    const Eigen::Vector3d& fix, const Eigen::Vector3d& previous_final,
    const Eigen::Vector3d& displacement) {
  return 0.5 * (fix + previous_final + displacement);
}

}  // namespace tagnav::estimators::togashi
