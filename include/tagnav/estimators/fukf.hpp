#pragma once
/// \file
/// `fukf` (S §5, eq. 18–37): a federated filter of two local UKFs on the 5-state model of
/// S eq. (16) with the same IMU inputs — local filter 1 observes the RFID ranges (eq. 19),
/// local filter 2 the wheel speed and compass (eq. 20) — fused by the master at every output
/// epoch (eq. 36–37, β_m = 0), after which both local filters are reset from the master with
/// P_j = P_g/β_j, Q_j = Q/β_j (eq. 34–35). β1/β2 = 0.05/0.95 when fewer than 4 tags were
/// measured, else 0.8/0.2 (S §5.4). Beyond S: radio ranges and GNSS fixes (χ²-gated) go to
/// local filter 1 (the position sensors), odometry speed to local filter 2 and its yaw rate
/// to the motion input of both; starts and sensor switches as fusion-ekf. docs/methods/fukf.md.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/estimators/song_common.hpp"
#include "tagnav/filter/ukf.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// Options of `fukf` (YAML keys = member names; `ukf:` holds alpha, beta, kappa; the
/// switches of `sensors` are top-level keys use_ranges, use_wheel, use_compass, use_imu,
/// use_gnss).
struct FukfOptions {
  song::CommonOptions common = [] {
    song::CommonOptions c;
    c.output_rate_hz = 10.0;  // S Table 3: 10 Hz; also the fusion rate
    return c;
  }();
  song::MotionNoise process_noise;
  double wheel_sigma_mps = 0.1;
  double compass_sigma_rad = 0.035;
  /// Not in S: σ [m/s] of the non-holonomic pseudo-measurement in local filter 2 (with the
  /// wheel speed); 0 = off, S's model (docs/methods/fusion-ekf.md).
  double nonholonomic_sigma_mps = 0.0;
  song::SensorSwitches sensors;  ///< which sensors update the local filters
  /// Not in S: hold the position while the car stands (`standstill:`; song_options.hpp).
  song::StandstillHold standstill;
  filter::MerweParameters sigma_points;       ///< α = 1, β = 2, κ = 0 (sigma_points.hpp)
  Eigen::Vector2d beta_few_tags{0.05, 0.95};  ///< [β1, β2] with < tag_threshold tags (S §5.4)
  Eigen::Vector2d beta_many_tags{0.8, 0.2};   ///< [β1, β2] otherwise
  int tag_threshold = 4;                      ///< "fewer than 4 tags" (S §5.4)
  double beta_window_s =
      1.0;  ///< tags counted over this window before a fusion [s] (one RFID cycle)
  /// Not in S: local filter 1's range update with the statistics of the shared scale (sigma
  /// points of β1 P1, not of S eq. 34's P1 = P/β1; the statistically linearised ranges then
  /// update P1 linearly), so that β1 = 0.05 does not starve the ranges (docs/methods/fukf.md
  /// "Long tunnels"; the χ² gate is not applied to these updates). The default since session
  /// 11 (issue 15: "fukf's information sharing must not starve RFID"; docs/methods/fukf.md
  /// "Session 11"). false: S eq. (34)'s update as written — what `tagnav reproduce song`
  /// runs — unless the divergence switch below engages.
  bool shared_scale_ranges = true;
  /// Not in S: the automatic switch to the shared-scale update when shared_scale_ranges is
  /// false (docs/methods/fukf.md "Long tunnels"; unused when it is true). Every range update of
  /// local filter 1 measures how far the ranges it reads are from its estimate, max |z - h(x)| /
  /// σ(d) over the group's ranges; while the median of that over the last `divergence_window_s` (at
  /// least `divergence_min_updates` updates) exceeds `divergence_sigmas`, the estimate has left the
  /// tags it reads and the ranges use the shared-scale update until the median falls below
  /// `recovered_sigmas` (0, the default since session 9: for the rest of the drive); else S's
  /// update. `divergence_sigmas: 0` = S's update always (unless shared_scale_ranges).
  double divergence_sigmas = 5.0;
  /// < divergence_sigmas (hysteresis); 0 = once engaged, the switch stays on (a drive whose
  /// ranges starved S's update keeps the sparse reach that starved it).
  double recovered_sigmas = 0.0;
  double divergence_window_s = 20.0;  ///< [s], > 0
  int divergence_min_updates = 10;    ///< >= 1
  /// Not in S: the faster engage of the same switch, a one-sided CUSUM on the signed range
  /// residuals of local filter 1's updates while it is on beta_few_tags (where S's update
  /// starves): per update s = sum of clamp((h(x) - z) / σ(d), ±3) / sqrt(n) over its n
  /// ranges (> 0: the estimate is farther from the tags it reads than they say),
  /// g = max(0, g + s - divergence_cusum_drift); the shared-scale update once g exceeds
  /// divergence_cusum_limit, released by the median rule above (recovered_sigmas).
  /// `divergence_cusum_limit: 0` = the median rule alone (session 8's switch).
  double divergence_cusum_drift = 2.0;   ///< [σ per update], > 0
  double divergence_cusum_limit = 15.5;  ///< [σ], >= 0; 0 = off
  void validate() const;
  [[nodiscard]] static FukfOptions from_yaml(const YAML::Node& node);
};

class FukfEstimator : public song::FilterDriver {
 public:
  using LocalFilter = filter::Ukf<song::MotionModel>;
  FukfEstimator(const EstimatorContext& context, const FukfOptions& options);
  [[nodiscard]] std::string name() const override { return "fukf"; }
  /// Local filter j (0 = RFID, 1 = wheel + compass), once initialised.
  [[nodiscard]] const LocalFilter* local_filter(int j) const {
    return locals_ ? &(*locals_)[static_cast<std::size_t>(j)] : nullptr;
  }
  /// β1, β2 used at the last fusion.
  [[nodiscard]] Eigen::Vector2d last_betas() const { return betas_; }
  /// Whether local filter 1's ranges use the shared-scale update now (divergence_sigmas).
  [[nodiscard]] bool shared_scale_active() const { return shared_scale_active_; }

 protected:
  std::optional<Estimate> estimate_at(double t) override;
  [[nodiscard]] bool started() const override { return locals_.has_value(); }
  bool initialise(double t) override;
  void predict_to(double t) override;
  void update_vehicle(const song::FusionMeasurement& wheel) override;
  void update_group(const song::FusionMeasurement& rows, const io::GnssRecord* gnss) override;
  /// To local filter 2, the in-vehicle sensors' filter.
  void update_zero_velocity(const song::FusionMeasurement& zero_velocity) override;
  [[nodiscard]] song::State state_now() const override { return (*locals_)[1].state(); }
  /// Local filter 2's covariance times β2 (S eq. 34 undone: the shared covariance's scale).
  [[nodiscard]] song::StateMatrix covariance_now() const override {
    return betas_(1) * (*locals_)[1].covariance();
  }
  /// Each local filter j to at least floor / β_j (S eq. 34's scale of the shared floor).
  void keep_position_covariance(const Eigen::Matrix2d& floor) override;

 private:
  void share(const song::State& x, const song::StateMatrix& P, const Eigen::Vector2d& betas);
  void apply(int j, const song::FusionMeasurement& measurement, std::size_t events);
  /// Local filter j's update (shared_scale_ranges for local filter 1's ranges).
  filter::UpdateResult update_local(int j, const song::FusionMeasurement& measurement);
  /// Records an update's range disagreement [σ] at t and re-evaluates the switch
  /// (divergence_sigmas).
  void observe_disagreement(double t, double sigmas);
  /// Adds an update's signed range residual [σ] to the CUSUM (divergence_cusum_*) and
  /// engages the switch when it exceeds the limit.
  void observe_residual_drift(double signed_sigmas);

  FukfOptions options_;
  std::optional<std::array<LocalFilter, 2>> locals_;
  song::StateMatrix P0_ = song::StateMatrix::Identity();
  Eigen::Vector2d betas_{0.05, 0.95};
  double t_filter_ = 0.0;
  struct Disagreement {
    double t;
    double sigmas;
  };
  /// The disagreements inside the window, oldest first, in a ring buffer (disagreement_head_,
  /// disagreement_count_) that grows, doubling, only when the window holds more updates than
  /// it ever did, and the median's scratch array: no allocation per range update.
  std::vector<Disagreement> disagreement_;
  std::size_t disagreement_head_ = 0;
  std::size_t disagreement_count_ = 0;
  std::vector<double> disagreement_scratch_;
  bool shared_scale_active_ = false;
  double residual_cusum_ = 0.0;  ///< divergence_cusum_* [σ]
  bool few_tags_ = true;         ///< local filters on beta_few_tags (S §5.4)
  int signals_since_output_ = 0;
};

[[nodiscard]] std::unique_ptr<Estimator> make_fukf_estimator(const EstimatorContext& context,
                                                             const YAML::Node& config);

}  // namespace tagnav::estimators
