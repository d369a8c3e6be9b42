#pragma once
/// \file
/// The posterior Cramér–Rao bound (PCRB) of the vehicle state along a drive (docs/bound.md):
/// the recursive Fisher information of Tichavský, Muravchik and Nehorai (1998) [Tichavsky98]
/// evaluated along the TRUE trajectory (groundtruth.csv) with the readings the dataset
/// actually decoded (rfid.csv: which tag, which antenna, when), the RSSI noise density of the
/// channel (shadowing, Rician fading, quantisation, outliers, per-tag r(1) spread) reduced to
/// its Fisher information per reading, the antenna lever arms, the in-vehicle sensors (IMU,
/// wheel, compass with their white noise and bias models) and the prior. The filtering bound
/// is the forward recursion; the smoothing bound uses the whole drive (two-filter form of the
/// information-form RTS smoother). σ are reported along-track, cross-track (from the road
/// when the dataset has one, else from the true heading) and horizontal.
///
/// No estimator that sees the same inputs can have an error covariance below the bound
/// (for unbiased estimators; docs/bound.md lists the model assumptions).

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tagnav/io/dataset.hpp"
#include "tagnav/sim/channel.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/sensors.hpp"

namespace tagnav::bound {

/// Progress report: stage ("forward", "backward") and the fraction of the stage done, [0, 1].
using ProgressCallback = std::function<void(std::string_view stage, double fraction)>;

/// What the bound knows about the radio channel and the in-vehicle sensors: the same models
/// the simulator uses (sim::ChannelOptions, sim::SensorOptions), so a scenario's own channel
/// gives the exact bound of its simulated drives.
struct ChannelInformation {
  sim::ChannelOptions channel;  ///< mean-power model and RSSI noise density
  sim::SensorOptions sensors;   ///< IMU / wheel / compass noise and bias models
  /// Antenna lever arms (body frame) [m]; empty = take them from the dataset (meta.antennas).
  std::vector<Eigen::Vector3d> antennas;
  /// Image model only: the road the tunnel walls follow (empty = the dataset's meta.road).
  std::optional<geo::RoadSpec> road;
  /// true when each tag's r(1) is known (tags.csv `r1`): the tag-to-tag spread is then not
  /// part of the reading noise.
  bool r1_known = false;
  std::string source;  ///< where it came from (scenario name, "dataset defaults", config file)
};

/// The channel and sensors of a scenario (after its profiles are applied).
[[nodiscard]] ChannelInformation channel_information(const sim::Scenario& scenario);

/// The channel and sensors of a dataset alone: log-distance channel with the documented
/// defaults of docs/bound.md (r(1) -70 dBm, n = 2, shadowing 2 dB, Rician K 6 dB, 1 dB
/// quantisation, the dataset's RSSI unit), sensor white noise from dataset.yaml's
/// noise_sigma figures where stated, r1_known when tags.csv has r1 for every tag.
[[nodiscard]] ChannelInformation channel_information(const io::Dataset& dataset);

/// Overrides `base` with a YAML file holding `channel:` and/or `sensors:` maps with the
/// keys (and `profile:`) of a scenario file (docs/scenarios.md). Throws tagnav::Error with
/// file, line and field on a bad file.
[[nodiscard]] ChannelInformation read_channel_information(const std::string& path,
                                                          ChannelInformation base);

/// Fisher information of one RSSI reading about its mean, from the full noise density.
struct ReadingInformation {
  double fisher_per_db2 = 0.0;     ///< J_eq = E[(d/dμ log p(r; μ))^2] [1/dB^2]
  double sigma_eq_db = 0.0;        ///< equivalent σ = 1/sqrt(J_eq) [dB]
  double gaussian_sigma_db = 0.0;  ///< sqrt(shadowing^2 + r1 spread^2) alone [dB]
};

/// Numerical quadrature of J_eq for the channel's noise density: Gaussian shadowing (+ r(1)
/// spread unless r1_known) convolved with the Rician log-power density, mixed with the
/// outlier density, quantised to the channel's step (averaged over the position of μ within
/// a step). Deterministic; ~1 ms.
[[nodiscard]] ReadingInformation reading_information(const sim::ChannelOptions& channel,
                                                     bool r1_known);

/// Options of the bound. Units in the names; validate() names the broken constraint.
struct BoundOptions {
  double epoch_interval_s = 0.1;  ///< output epochs every this [s], in [0.001, 60]
  double max_step_s = 0.05;       ///< longest propagation step (linearisation) [s], in (0, 1]
  /// Measurements share one recursion step per batch of this length [s], in [0, max_step_s]:
  /// each is mapped to the batch's end through the deterministic motion over the gap (the
  /// process noise over <= batch_s is neglected, docs/bound.md). 0 = every measurement at
  /// its own time (exact, slower on 100 Hz wheel data).
  double batch_s = 0.05;
  double start_position_sigma_m = 3.0;  ///< prior σ per horizontal axis [m], > 0
  double start_speed_sigma_mps = 2.0;   ///< prior σ of the speed [m/s], > 0
  double start_yaw_sigma_rad = 0.3;     ///< prior σ of the heading [rad], > 0
  /// Motion noise when the dataset has no IMU: white longitudinal acceleration and yaw
  /// acceleration densities of a constant-speed, constant-yaw-rate model.
  double no_imu_accel_psd_mps2_per_sqrt_hz = 1.0;      ///< > 0 [m/s^2/sqrt(Hz)]
  double no_imu_yaw_rate_psd_radps_per_sqrt_hz = 0.2;  ///< > 0 [rad/s/sqrt(Hz)]
  /// Image (tunnel) channel only: baseline [m] of the central difference that gives the
  /// gradient of the mean RSSI with respect to the antenna position. 0 = one carrier
  /// wavelength c/f, which averages out the sub-wavelength interference ripple no estimator
  /// can know (docs/bound.md "Tunnels"); 1e-3 gives the exact gradient of the coherent sum.
  /// In [0, 10].
  double image_gradient_baseline_m = 0.0;
  bool use_rfid = true;     ///< count the RSSI readings
  bool use_imu = true;      ///< IMU as the motion input (else the no-IMU motion model)
  bool use_wheel = true;    ///< wheel speed (when the sensor is present)
  bool use_compass = true;  ///< compass (when the sensor is present)
  /// GNSS fixes of gnss.csv (position with each fix's σ; speed and course when the sensor
  /// model states their noise), when the dataset has any
  bool use_gnss = true;
  /// Summary (RMS) over epochs in [summary_start_s, summary_end_s] (e.g. S's in-tunnel
  /// 7-68 s); end < start = the whole drive.
  double summary_start_s = 0.0;
  double summary_end_s = -1.0;
  void validate() const;  ///< throws tagnav::Error (field = option name)
};

/// The bound at one epoch: 1σ of the position error any estimator could reach [m].
struct EpochBound {
  double t = 0.0;             ///< [s]
  double along_m = 0.0;       ///< filtering, along-track
  double cross_m = 0.0;       ///< filtering, cross-track
  double horizontal_m = 0.0;  ///< filtering, sqrt(trace of the 2x2 position block)
  double smooth_along_m = 0.0;
  double smooth_cross_m = 0.0;
  double smooth_horizontal_m = 0.0;
  double speed_mps = 0.0;    ///< filtering σ of the speed [m/s]
  double yaw_rad = 0.0;      ///< filtering σ of the heading [rad]
  std::size_t readings = 0;  ///< RSSI readings counted since the previous epoch
};

/// The bound over a whole drive.
struct BoundResult {
  std::vector<EpochBound> epochs;  ///< time-ordered
  double rms_along_m = 0.0;        ///< RMS over the summary window of the filtering σ
  double rms_cross_m = 0.0;
  double rms_horizontal_m = 0.0;
  double smooth_rms_along_m = 0.0;  ///< same, smoothing bound
  double smooth_rms_cross_m = 0.0;
  double smooth_rms_horizontal_m = 0.0;
  ReadingInformation reading;        ///< the per-reading information used
  std::size_t readings_used = 0;     ///< rfid.csv rows counted
  std::size_t readings_skipped = 0;  ///< unknown tag or antenna, or outside the truth
  std::size_t gnss_fixes_used = 0;   ///< gnss.csv fixes counted
  std::string source;                ///< ChannelInformation::source

  /// The bound at time t, linearly interpolated between epochs; nullopt outside them.
  [[nodiscard]] std::optional<EpochBound> at(double t) const;
};

/// The PCRB of `dataset`'s drive. Needs groundtruth.csv (throws tagnav::Error field
/// "groundtruth" otherwise) and the antennas. `progress` may be empty.
[[nodiscard]] BoundResult compute_bound(const io::Dataset& dataset,
                                        const ChannelInformation& information,
                                        const BoundOptions& options,
                                        const ProgressCallback& progress = {});

/// Simulates `scenario` with `seed` (as `tagnav simulate`) and bounds that drive with the
/// scenario's own channel and sensors.
[[nodiscard]] BoundResult compute_scenario_bound(const sim::Scenario& scenario, std::uint64_t seed,
                                                 const BoundOptions& options,
                                                 const ProgressCallback& progress = {});

/// The bound of `scenario`'s drive from its EXPECTED decoded readings, without drawing any
/// noise: each live tag transmits at its phase + k T_tx (the seed's phases, dead tags and
/// outages); a transmission is decoded with probability P(strongest antenna >= sensitivity)
/// e^{-2G} (ALOHA with capture on the mean powers) and each antenna reads it with P(its
/// power >= sensitivity) under the reading noise density; the readings' information is
/// weighted by these probabilities. Smooth in the design parameters (no shadowing or
/// collision draws), for planning sweeps; docs/bound.md compares it with the
/// decoded-readings bound (within ~3 % on the Togashi presets, up to ~25 % higher in the
/// Song tunnel).
[[nodiscard]] BoundResult compute_expected_bound(const sim::Scenario& scenario, std::uint64_t seed,
                                                 const BoundOptions& options,
                                                 const ProgressCallback& progress = {});

/// Version of the bound CSV format (first line `# tagnav bound v1`).
inline constexpr int kBoundCsvVersion = 1;

/// Writes the per-epoch CSV (docs/bound.md: header comment, then
/// t,along_m,cross_m,horizontal_m,smooth_along_m,smooth_cross_m,smooth_horizontal_m,
/// speed_mps,yaw_rad,readings). Throws tagnav::Error when the file cannot be written.
void write_bound_csv(const BoundResult& result, const std::string& path);

/// Reads a bound CSV written by write_bound_csv (epochs only; the summary is recomputed over
/// the whole file). Throws tagnav::Error with file, line and field.
[[nodiscard]] BoundResult read_bound_csv(const std::string& path);

}  // namespace tagnav::bound
