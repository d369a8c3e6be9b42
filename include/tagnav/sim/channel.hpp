#pragma once
/// \file
/// RF channel of the simulator, per tag x antenna link (docs/simulator.md):
///  - mean received power: log-distance path loss r(d) = r(1) - 10 n log10 d (T eq. 1 with
///    n = 2, T Table V) with a tag-to-tag spread of r(1); or a ray-optical image model for
///    tunnels and rooms (coherent sum over wall/floor/ceiling images), where RSSI is not
///    log-linear in distance (the reason for S Table 1);
///  - log-normal shadowing, spatially correlated along the path (Gudmundson: exponential
///    autocorrelation in travelled distance), one AR(1) process per link;
///  - small-scale fading (Rician with factor K, Rayleigh for K = 0), per packet, in dB;
///  - receiver sensitivity and hard maximum range, RSSI unit (dBm or S's normalised 0-255)
///    and quantisation;
///  - medium access: every tag transmits every T_tx with a random phase (T: 3 s); packets
///    last air_time and collide (pure ALOHA, optional capture);
///  - fault injection: dead tags, RSSI outliers, receiver outages.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "tagnav/io/dataset.hpp"
#include "tagnav/sim/outage.hpp"
#include "tagnav/sim/random.hpp"

namespace tagnav::sim {

/// Mean-power model.
enum class PropagationModel {
  kLogDistance,  ///< r(1) - 10 n log10(d)
  kImage,        ///< coherent ray-optical image sum (tunnel, room, or ground only)
};

/// Small-scale fading model.
enum class FadingModel { kNone, kRayleigh, kRician };

/// Geometry of the reflecting surfaces for PropagationModel::kImage. Walls are vertical
/// planes at lateral offsets -width/2 and +width/2 about the road centreline, the floor is
/// the road surface and the ceiling is `height_m` above it. A surface with a zero
/// reflection coefficient (or width/height 0) is absent.
struct ImageModelOptions {
  double width_m = 0.0;   ///< wall separation [m]; 0 = no walls (use the road width: see scenario)
  double height_m = 0.0;  ///< ceiling height [m]; 0 = no ceiling
  double wall_reflection = -0.6;     ///< amplitude reflection coefficient, in [-1, 1]
  double floor_reflection = -0.4;    ///< in [-1, 1]
  double ceiling_reflection = -0.6;  ///< in [-1, 1]
  int max_order = 3;                 ///< maximum reflections per axis, 0..10
  double frequency_hz = 433e6;       ///< carrier [Hz] (wavelength c / f)
};

/// All channel parameters. Units in the names; validate() names the broken constraint.
struct ChannelOptions {
  /// The RFID reader is fitted: false = no rfid.csv (a drive with other sensors only, e.g. a
  /// ranging radio to anchors).
  bool present = true;
  PropagationModel propagation = PropagationModel::kLogDistance;
  double r1_dbm = -70.0;                   ///< mean RSSI at 1 m (T Table V) [dBm]
  double r1_spread_db = 0.0;               ///< 1-sigma tag-to-tag spread of r(1) [dB], >= 0
  double path_loss_exponent = 2.0;         ///< n (log-distance only), in (0, 10]
  double shadowing_sigma_db = 0.0;         ///< log-normal shadowing 1-sigma [dB], >= 0
  double shadowing_decorrelation_m = 5.0;  ///< Gudmundson decorrelation distance [m], > 0
  FadingModel fading = FadingModel::kNone;
  double rician_k_db = 6.0;         ///< Rician K factor [dB] (kRician only)
  ImageModelOptions image;          ///< kImage only
  double sensitivity_dbm = -102.0;  ///< weakest receivable power [dBm]
  double max_range_m = 40.0;        ///< hard communication range [m] (T: 40 m), > 0
  io::RssiUnit unit = io::RssiUnit::kDbm;
  /// Linear map dBm -> normalised 0..255 (kNormalised255): value = 255 (P - at_0)/(at_255 - at_0).
  double normalised_dbm_at_0 = -90.0;
  double normalised_dbm_at_255 = -30.0;
  double quantisation_step = 1.0;  ///< RSSI resolution in the output unit, >= 0 (0 = none)
  double tx_interval_s = 3.0;      ///< T_tx (T Table IV: 3 s) [s], > 0
  double tx_jitter_s = 0.0;        ///< uniform +- jitter of each transmission [s], < T_tx / 2
  double air_time_s = 0.0;         ///< packet duration [s], >= 0 (0 = no collisions)
  /// A packet survives an overlap when it is at least this much stronger than every
  /// overlapping packet (capture effect) [dB]; infinity = pure ALOHA (any overlap kills both).
  double capture_threshold_db = std::numeric_limits<double>::infinity();
  double dead_tag_fraction = 0.0;    ///< share of tags that never transmit, in [0, 1]
  double outlier_probability = 0.0;  ///< per reading, in [0, 1]
  double outlier_sigma_db = 15.0;    ///< 1-sigma of an outlier's offset [dB], in [0, 100)
  /// Mean of an outlier's offset [dB], in [-100, 100]: 0 = symmetric outliers; e.g. +20 with
  /// sigma 0 = every outlier reads exactly 20 dB too strong (a reflection that adds power).
  double outlier_offset_db = 0.0;
  std::vector<Outage> outages;          ///< fixed receiver outages
  double outage_rate_per_min = 0.0;     ///< random outages (Poisson) [1/min], >= 0
  double outage_mean_duration_s = 1.0;  ///< exponential mean duration [s], > 0
  bool write_tag_r1 = false;  ///< write each tag's true r(1) to tags.csv (perfect calibration)

  /// Throws tagnav::Error (field = option name) when a constraint is broken.
  void validate() const;
};

/// Road coordinates of one end of a link (geo::Road station/offset, height above the road).
struct LinkEnd {
  double station_m = 0.0;
  double offset_m = 0.0;
  double height_m = 0.0;
};

/// Mean received power [dBm] of a link with 3-D length distance_m (clamped to >= 0.1 m) for
/// a tag whose r(1) is r1_dbm. The image model also uses the two ends' road coordinates
/// (the tunnel is unrolled along the station; exact for straight tunnels).
[[nodiscard]] double mean_received_power_dbm(const ChannelOptions& options, double r1_dbm,
                                             double distance_m, const LinkEnd& tag,
                                             const LinkEnd& antenna);

/// Small-scale fading gain [dB] for the unit normal deviates (x, y): 10 log10 |h|^2 with
/// h = sqrt(K/(K+1)) + sqrt(1/(2(K+1))) (x + j y); E|h|^2 = 1. 0 for FadingModel::kNone.
[[nodiscard]] double fading_gain_db(const ChannelOptions& options, double x, double y);

/// Converts a power in dBm to the output unit, adds nothing, quantises and clamps to the
/// unit's range ([-130, 0] dBm or [0, 255]).
[[nodiscard]] double to_output_unit(const ChannelOptions& options, double power_dbm);

/// Valid range of the output unit (for DatasetMeta::rssi_min/max).
void output_unit_range(const ChannelOptions& options, double* min_value, double* max_value);

/// Log-normal shadowing of many links: an AR(1) process per link key in travelled distance,
/// x_k = rho x_{k-1} + sqrt(1 - rho^2) sigma e_k, rho = exp(-|d_k - d_{k-1}| / d_c)
/// (Gudmundson 1991). Draws are addressed by (link, sample counter), so the values do not
/// depend on the order in which links are visited. Memory is proportional to the links seen
/// recently: prune() forgets links not used for a long distance (their correlation is gone).
class ShadowingField {
 public:
  ShadowingField(double sigma_db, double decorrelation_m, RandomStream stream);
  /// Shadowing [dB] of `link` at travelled distance `travelled_m` (non-decreasing per link).
  double sample(std::uint64_t link, double travelled_m);
  /// Forgets links last sampled more than `forget_after_m` before `travelled_m`.
  void prune(double travelled_m, double forget_after_m);
  [[nodiscard]] std::size_t active_links() const noexcept { return links_.size(); }

 private:
  struct State {
    double value = 0.0;
    double travelled_m = 0.0;
    std::uint64_t count = 0;
  };
  double sigma_db_;
  double decorrelation_m_;
  RandomStream stream_;
  std::unordered_map<std::uint64_t, State> links_;
};

/// One packet seen by the medium-access model.
struct AirPacket {
  double start_s = 0.0;    ///< transmission start [s]
  double power_dbm = 0.0;  ///< power at the receiver (strongest antenna) [dBm]
};

/// Pure-ALOHA / capture collision resolution over packets sorted by start time: result[i] is
/// true when packet i is received, i.e. every other packet overlapping it in time (|start_i -
/// start_j| < air_time) is at least capture_threshold_db weaker. With an infinite threshold
/// the success probability of a packet at offered load G (packets per air time) is e^(-2G).
[[nodiscard]] std::vector<bool> resolve_collisions(const std::vector<AirPacket>& packets,
                                                   double air_time_s, double capture_threshold_db);

}  // namespace tagnav::sim
