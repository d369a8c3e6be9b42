#pragma once
/// \file
/// Method `togashi`: multi-antenna pair-wise positioning with dynamic weighting (T Tab. I,
/// eq. (1)-(7)), as a streaming estimator. docs/methods/togashi.md lists every option with
/// its equation and every interpretation of the paper.

#include <cstddef>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/imu_displacement.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/togashi_geometry.hpp"
#include "tagnav/estimators/togashi_standstill.hpp"

namespace YAML {
class Node;
}
namespace tagnav::site {
struct Tag;
}

namespace tagnav::estimators {

/// How the vehicle centre is formed from the antenna estimates (T eq. (5)).
enum class TogashiCentreMethod {
  kAntennaPairs,  ///< mean of the per-pair candidates N_ij (T eq. (5), Fig. 4) — the paper's
  kRigidFit,      ///< all-antenna least-squares rigid fit (2-D Umeyama), also gives yaw
};

/// Where the velocity for T eq. (2)'s displacement (and eq. (7)) comes from.
enum class TogashiVelocitySource {
  /// Least-squares fit of the recent fixes (with the IMU acceleration integrals), re-made at
  /// every epoch: each epoch's velocity is as good as a few metre-level fixes allow.
  kTrack,
  /// IMU-propagated velocity (T SIII: "integration of the acceleration data"): carried from
  /// epoch to epoch by the gravity-removed level-frame acceleration, the track fit only as a
  /// slow complementary correction with time constant `velocity_time_constant_s`.
  kImuPropagated,
};

/// Options of the `togashi` estimator (YAML keys = member names; docs/methods/togashi.md).
struct TogashiOptions {
  double estimation_interval_s = 1.0;  ///< T Tab. IV: one estimate per second [s], > 0
  /// Receptions used at t_n: those in (t_n - window, t_n] [s], > 0. Default: the signals since
  /// the previous estimate (T Tab. IV: T = 1 s), the per-estimation count of T Figs. 7-8; a
  /// window of the tags' 3 s transmit interval lets every tag in range contribute but ages
  /// the receptions eq. (2) has to move (docs/methods/togashi.md, Findings).
  double reception_window_s = 1.0;
  /// Window while no track exists yet to give the velocity for eq. (2) [s], > 0: receptions
  /// are then used uncompensated, so a short window limits the smear.
  double bootstrap_window_s = 1.0;

  double r1_dbm = -70.0;           ///< T eq. (1) RSSI at 1 m (T Tab. V) when a tag has no own r1
  bool use_tag_r1 = true;          ///< prefer the tag's calibrated r1 from tags.csv
  double min_distance_m = 0.05;    ///< distances are clamped to >= this [m], > 0 (keeps log finite)
  double distance_cutoff_m = 0.0;  ///< B of T Fig. 10: drop signals with d > B [m]; 0 = no cut-off
  double min_tag_separation_m =
      togashi::kDefaultMinTagSeparationM;  ///< eq. (3) coincident pair [m]

  togashi::WeightingOptions weighting;  ///< eq. (4): YAML keys epsilon_m, max_exponent

  TogashiCentreMethod centre_method =
      TogashiCentreMethod::kAntennaPairs;  ///< "antenna-pairs" | "rigid-fit"
  /// Antennas that need an estimate for a fix; 0 = all antennas of the vehicle (eq. (5) runs
  /// over all |X'| antennas). >= 0, and >= 2 when not 0.
  int min_antennas = 0;

  bool dead_reckoning_blend = true;  ///< T eq. (6)-(7)
  double max_blend_gap_s = 3.0;      ///< restart the blend (eq. (6)) after a longer gap [s], > 0

  bool compensate_displacement = true;  ///< T eq. (2): virtual tag positions
  bool lever_arm_rotation = true;  ///< displace each antenna, not only the centre (turning car)
  double track_window_s = 5.0;     ///< fixes used for the velocity/heading fit [s], > 0
  int track_min_fixes = 3;         ///< fixes needed in that window, >= 2 (docs: calibration)
  /// "track" | "imu-propagated" (docs/methods/togashi.md, "Displacement").
  TogashiVelocitySource velocity_source = TogashiVelocitySource::kTrack;
  /// Complementary blend of the IMU-propagated velocity with the track fit's velocity: gain
  /// max(1/(k+1), 1 - exp(-dt/tau)) at the k-th correction (a running mean first, then a
  /// fading memory of time constant tau) [s], > 0. Only for velocity_source imu-propagated.
  double velocity_time_constant_s = 5.0;
  /// Re-compensation of the bootstrap (docs/methods/togashi.md, "Displacement"): at the first
  /// epoch with a track, the stored bootstrap epochs are solved again (eq. (2)-(5)) with the
  /// track's velocity over the full reception window, the track is refitted from those fixes,
  /// and this repeats until eq. (2)'s window displacement changes by less than
  /// `recompensation_tolerance_m` or `recompensation_max_iterations` is reached. Causal: only
  /// receptions and IMU samples up to the current epoch are used.
  bool recompensate_bootstrap = false;
  int recompensation_max_iterations = 10;    ///< >= 1
  double recompensation_tolerance_m = 0.01;  ///< [m], > 0
  /// Velocity and heading offset from compensated fixes only (eq. (2) applied), once at least
  /// `track_min_fixes` of them are in the track window; bootstrap fixes are used until then.
  bool track_compensated_only = false;
  /// Bootstrap epochs (no track yet, receptions uncompensated) output their fix carried from
  /// its weighted mean reception time to t_n with the velocity of a fit on the fixes so far
  /// (from the second fix on), instead of the fix itself, which lags by ~speed x half the
  /// bootstrap window. Eq. (2) still waits for `track_min_fixes`.
  bool bootstrap_extrapolation = true;
  bool require_imu = true;     ///< no IMU over the window -> no fix
  ImuDisplacementOptions imu;  ///< YAML map `imu:` (gravity_mps2, tilt_from_accelerometer, ...)

  double lane_sigma_m = 0.0;  ///< lateral 1-sigma for lane_prob [m]; 0 = crisp (prob 1 in a lane)

  /// Zero-velocity detection (YAML map `standstill:`): while stopped, eq. (2) moves nothing,
  /// the receptions since the stop are used and the fixes are averaged, the velocity is 0
  /// (docs/methods/togashi.md, "Standstill").
  togashi::StandstillOptions standstill;

  /// Throws tagnav::Error naming the broken constraint.
  void validate() const;
  /// Reads a YAML map (null = defaults). Unknown keys and bad values throw tagnav::Error with
  /// the key and the YAML line (`source` names the file).
  [[nodiscard]] static TogashiOptions from_yaml(const YAML::Node& node,
                                                const std::string& source = "");
};

/// What happened in one estimation epoch (for experiments and diagnostics).
struct TogashiEpoch {
  double t = 0.0;
  bool fix = false;
  std::string no_fix_reason;                 ///< empty when fix
  bool bootstrap = false;                    ///< no track yet: receptions used without eq. (2)
  bool bootstrap_extrapolated = false;       ///< bootstrap_extrapolation moved the output
  bool stopped = false;                      ///< the zero-velocity detector held the car
  std::vector<int> signals_per_antenna;      ///< receptions used per antenna
  std::vector<bool> antenna_valid;           ///< antenna got an eq. (4) position
  std::vector<Eigen::Vector3d> antenna_enu;  ///< X'_r [m] (valid ones)
  std::size_t pairs = 0;                     ///< eq. (3) points computed, all antennas
  std::size_t pairs_rejected = 0;            ///< coincident virtual tags
  std::size_t beyond_cutoff = 0;             ///< signals dropped by B
  int max_exponent_reached = 0;              ///< largest m over the antennas
  /// Re-compensation of the bootstrap at this epoch (recompensate_bootstrap): fixed-point
  /// iterations run (0 = none) and the last change of the window displacement [m].
  int recompensation_iterations = 0;
  double recompensation_change_m = 0.0;
  /// Eq. (2)'s centre displacement v(t_n - reception_window_s, t_n) from the velocity in use
  /// [m]: that of the oldest reception the window can hold; zero when not tracking.
  Eigen::Vector3d window_displacement_enu = Eigen::Vector3d::Zero();
  bool has_window_displacement = false;  ///< tracking and the IMU covers the whole window
  Eigen::Vector3d fix_enu = Eigen::Vector3d::Zero();    ///< C'(t_n) [m]
  Eigen::Vector3d final_enu = Eigen::Vector3d::Zero();  ///< C''(t_n) [m]
};

/// The `togashi` estimator on the event pipeline (event_pipeline.hpp): the pipeline checks
/// the events, resolves tags and antennas and calls estimate_at every estimation_interval_s
/// from the first event on (EpochGrid::kFromFirstEvent, T Tab. IV).
class TogashiEstimator final : public EventPipeline {
 public:
  /// Needs context.meta (antennas), context.tags; context.ranging optional (default T eq. (1),
  /// which needs dBm). Throws tagnav::Error when they are missing or the options are invalid.
  TogashiEstimator(const EstimatorContext& context, TogashiOptions options);

  [[nodiscard]] std::string name() const override { return "togashi"; }

  [[nodiscard]] const TogashiOptions& options() const noexcept { return options_; }
  /// Every epoch so far, in time order.
  [[nodiscard]] const std::vector<TogashiEpoch>& epochs() const noexcept { return epochs_; }
  /// Why epochs had no fix: reason -> count.
  [[nodiscard]] const std::map<std::string, std::size_t>& no_fix_reasons() const noexcept {
    return no_fix_reasons_;
  }

 private:
  struct Reception {
    double t = 0.0;
    int antenna = 0;
    Eigen::Vector3d tag_enu = Eigen::Vector3d::Zero();
    double distance_m = 0.0;
    double log_distance = 0.0;  ///< ln d, once per reception (eq. (4) works on ln d_a d_b)
  };
  /// One fix as the track fit sees it: C' with the eq. (2) compensation taken out again, so
  /// that it does not depend on the velocity used to make it (no feedback loop), and the
  /// weighted mean reception time and IMU level-frame position of the signals behind it.
  struct TrackFix {
    double t = 0.0;
    bool has_imu = false;
    Eigen::Vector3d uncompensated_enu = Eigen::Vector3d::Zero();  ///< C' - weighted compensation
    double mean_reception_t = 0.0;                                ///< sum w (s_a + s_b) / 2
    Eigen::Vector3d mean_level_position =
        Eigen::Vector3d::Zero();  ///< sum w (P_a(s_a) + P_a(s_b)) / 2
    double earliest_reception_t = 0.0;
    double yaw = 0.0;          ///< rigid-fit yaw
    bool compensated = false;  ///< made with eq. (2) (a track existed), not a bootstrap fix
    bool recompensation_tried = false;  ///< recompensate_bootstrap already re-solved it
  };
  struct Motion {  ///< velocity and heading from the track, for eq. (2) and eq. (7)
    Eigen::Vector3d velocity_ref = Eigen::Vector3d::Zero();  ///< ENU velocity at t_ref [m/s]
    /// Horizontal covariance of velocity_ref from the fit's residuals [m^2/s^2].
    Eigen::Matrix2d velocity_covariance = Eigen::Matrix2d::Zero();
    double t_ref = 0.0;
    double yaw_offset = 0.0;  ///< ENU yaw - IMU level-frame yaw [rad]
  };
  /// One eq. (2)-(5) solution at epoch t from the receptions of (t - window, t].
  struct FixSolution {
    bool ok = false;
    std::string reason;                                ///< no-fix reason when !ok
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< C'(t)
    double yaw = 0.0;                                  ///< eq. (5) centre method's yaw
    int signals_used = 0;
    /// Horizontal covariance of C'(t) [m^2] (docs/methods/togashi.md, "Uncertainty").
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    TrackFix track_fix;
  };

  // EventPipeline hooks.
  void on_imu(const io::ImuRecord& imu) override;
  void on_odometry(const io::OdometryRecord& odometry) override;
  void on_group(const EventGroup& group) override;
  std::optional<Estimate> estimate_at(double t) override;
  void on_epochs_skipped(std::size_t count) override;
  /// Without any fix: "no estimate from N events (M epochs without fix: the commonest
  /// reason)".
  [[nodiscard]] std::string not_started_reason() const override;

  void ingest(const TagReading& reading);
  /// One epoch t_n (T Tab. I): the estimate, or nullopt (the reason in epochs_.back()).
  std::optional<Estimate> run_epoch(double t);
  void no_fix(TogashiEpoch& epoch, const std::string& reason);
  /// The track fit over the fixes before t; false with fewer than `min_fixes`.
  [[nodiscard]] bool estimate_motion(double t, Motion& motion, int min_fixes) const;
  /// T eq. (2)-(5) at epoch t (eq. (2) with `motion` when `tracking`); fills the per-antenna
  /// fields of `epoch`. Does not change the estimator's state.
  [[nodiscard]] FixSolution solve_fix(double t, double window, bool tracking, const Motion& motion,
                                      TogashiEpoch& epoch) const;
  /// recompensate_bootstrap: re-solves the bootstrap fixes of the track with the velocity of
  /// `motion` until the fixed point; updates `motion` and the track. Returns the iterations.
  int recompensate_bootstrap_fixes(double t, Motion& motion, double& last_change_m);
  /// Eq. (2)'s displacement from s to t with `motion` (the IMU covers s, t and t_ref).
  [[nodiscard]] Eigen::Vector3d motion_displacement(double s, double t, const Motion& motion) const;
  /// velocity_source imu-propagated: the carried velocity at t, corrected by the track fit
  /// when there is one (`have_track`); false when there is neither.
  [[nodiscard]] bool propagate_velocity(double t, bool have_track, Motion& motion);
  [[nodiscard]] double distance_from_rssi(double rssi, const site::Tag& tag) const;
  /// The velocity in use at t (for the output and the zero-velocity detector).
  [[nodiscard]] Eigen::Vector3d velocity_at(double t, const Motion& motion) const;
  /// A stopped epoch: the fix from the receptions since the stop (nothing to move), averaged
  /// with the stop's earlier fixes; velocity 0.
  std::optional<Estimate> run_stopped_epoch(double t, TogashiEpoch& epoch);
  /// The estimate of a fixed epoch; keeps it as the previous final position.
  Estimate emit(double t, const Eigen::Vector3d& position, double yaw,
                const Eigen::Vector3d& velocity, bool has_velocity,
                const Eigen::Matrix2d& covariance, bool has_covariance, int signals_used,
                bool tracking, const TrackFix& track_fix, TogashiEpoch& epoch);

  TogashiOptions options_;
  std::vector<Eigen::Vector3d> lever_arms_;
  ImuDisplacement imu_;
  std::deque<Reception> receptions_;
  std::deque<TrackFix> track_;
  // IMU-propagated velocity (velocity_source imu-propagated): ENU velocity at velocity_t_.
  bool have_velocity_ = false;
  double velocity_t_ = 0.0;
  Eigen::Vector3d velocity_enu_ = Eigen::Vector3d::Zero();
  double velocity_yaw_offset_ = 0.0;
  std::size_t velocity_corrections_ = 0;  ///< track corrections since the velocity was (re)set
  togashi::StandstillDetector standstill_;
  // The current stop: weighted sums of its fixes (position, yaw as sin/cos, covariance),
  // weights = receptions used.
  std::size_t stop_fixes_ = 0;
  double stop_weight_sum_ = 0.0;
  Eigen::Vector3d stop_position_sum_ = Eigen::Vector3d::Zero();
  double stop_sin_sum_ = 0.0;
  double stop_cos_sum_ = 0.0;
  Eigen::Matrix2d stop_covariance_sum_ = Eigen::Matrix2d::Zero();
  bool have_final_ = false;
  bool final_tracking_ = false;  ///< the last final position was made with a track (eq. (2))
  double final_t_ = 0.0;
  Eigen::Vector3d final_enu_ = Eigen::Vector3d::Zero();
  Eigen::Matrix2d final_covariance_ = Eigen::Matrix2d::Zero();  ///< of final_enu_ [m^2]
  std::vector<TogashiEpoch> epochs_;
  std::map<std::string, std::size_t> no_fix_reasons_;
};

/// Registry factory: options from `config` (see TogashiOptions::from_yaml).
[[nodiscard]] std::unique_ptr<Estimator> make_togashi_estimator(const EstimatorContext& context,
                                                                const YAML::Node& config);

}  // namespace tagnav::estimators
