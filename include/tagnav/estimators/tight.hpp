#pragma once
/// \file
/// `tight` (SPEC §4.3 "tight"; docs/methods/tight.md): tagnav's own method. One filter for
/// the whole vehicle — position, speed along body x, heading, gyro / accelerometer / wheel /
/// compass biases (tight_model.hpp) — propagated with every IMU sample, updated by every
/// RSSI reading at its own reception time in the RSSI domain (h = r1 − 10 n log10 d with the
/// antenna's lever arm, Huber-reweighted, χ²-gated) and by wheel, compass and zero-velocity
/// rows. It starts without GNSS from a multi-hypothesis search over the road (station ×
/// lateral position × direction [× speed]) and commits when one hypothesis dominates; it
/// smooths (fixed-interval RTS with `smooth: true`, fixed-lag with `smoother_lag_s`) and
/// gives lanes as probabilities from an HMM over the filter's cross-track distribution.

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/tight_filter.hpp"
#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/estimators/tight_model.hpp"

namespace YAML {
class Node;
}

namespace tagnav::estimators {

/// Default RSSI σ on dBm data [dB] (TightOptions::rssi_sigma = 0).
inline constexpr double kDefaultRssiSigmaDb = 4.0;
/// Default RSSI σ on S's normalised 0–255 scale [units]: ≈ 2.8 dB of the song channel at
/// 255 / 60 units per dB (docs/methods/tight.md). 4 units (≈ 0.9 dB) there made the filter
/// gate 98 % of a 1-hour drive's readings and dead-reckon 1.4 km past the truth.
inline constexpr double kDefaultRssiSigma255 = 12.0;

/// Options of `tight` (YAML keys = member names; nested maps as named). Units in the names.
struct TightOptions {
  double output_rate_hz = 10.0;  ///< estimate epochs per second, (0, 1000]
  /// RSSI law: unset r1 / exponent come from the ranging model (a log-distance fit of its
  /// expected_rssi), else −70 dBm / 2 on dBm data (T Table V). Per-tag r1 (tags.csv) wins.
  struct Ranging {
    std::optional<double> r1;        ///< RSSI at 1 m, dataset unit
    std::optional<double> exponent;  ///< path-loss exponent n > 0
    /// Readings whose law-implied distance exceeds this are not used (receiver-sensitivity
    /// truncation biases them; they carry little position information) [m], > 0.
    double max_range_m = 30.0;
    /// true: the RSSI σ from the ranging model's σ(d) (through dh/dd), else `rssi_sigma`.
    bool sigma_from_model = false;
  } ranging;
  /// The ray-optical image law (tight_image.hpp) instead of a law of distance alone: set
  /// `frequency_mhz` (the carrier: the user's hardware) to use it; it needs a road (the
  /// cross-section: walls at ± width/2, ceiling at the road's height_m). Its r1 is
  /// ranging.r1 (else −70 dBm); the coefficients are fitted by self_calibration when on.
  struct Image {
    std::optional<double> frequency_mhz;  ///< carrier [MHz], (1, 1e5); unset = not used
    double wall_reflection = -0.5;        ///< amplitude reflection coefficients, [-1, 1]
    double floor_reflection = -0.5;
    double ceiling_reflection = -0.5;
    int max_order = 3;               ///< reflections per axis, 0..6
    std::optional<double> width_m;   ///< wall separation [m]; unset = the road width
    std::optional<double> height_m;  ///< ceiling height [m]; unset = the road's height_m
    double units_per_db = 1.0;       ///< dataset RSSI units per dB (1 for dBm), > 0
    /// true: once committed, each row predicts the *expected* power over the filter's
    /// antenna-position uncertainty (tight_image.hpp, ImageLink::position_covariance): the
    /// cross terms of the image sum fade by exp(−½ k² vᵀΣv) where the fringes are finer than
    /// the uncertainty, so an unsure filter sees the smooth (incoherent) law and a sure one
    /// the coherent fringes. false: the coherent law always (sessions 5–11). The start
    /// search's hypotheses use it too when Start::fringe_averaging is set.
    /// Default true since session 12 (docs/methods/tight.md "Session 12").
    bool fringe_averaging = true;
  } image;
  /// RSSI 1σ in the dataset unit (shadowing + fading), > 0; 0 (default) = from the unit:
  /// kDefaultRssiSigmaDb on dBm data, kDefaultRssiSigma255 on S's normalised 0–255 scale.
  double rssi_sigma = 0.0;
  double huber_k = 1.5;              ///< Huber threshold [σ of the innovation], 0 = Gaussian
  double gate_probability = 0.9999;  ///< χ² gate of every row, in [0, 1); 0 = off
  /// Statistical linearisation of the committed filter's RSSI rows (tight_linearisation.hpp,
  /// docs/methods/tight.md "Session 17"): while the position's larger 1σ exceeds above_m, a
  /// row is predicted by sigma points over the position's uncertainty — its mean, its
  /// regression on the position and that regression's residual variance (added to the row's
  /// noise) — instead of the first-order value and slope at the mean. A filter 2 m off on a
  /// sparse layout is then not linearised on the flat part of the law, where the readings
  /// that would pull it back look like outliers. A sure filter (the dense layouts, σ of a few
  /// cm) keeps the first-order row: there the two agree and the sigma points cost 4 more law
  /// evaluations per row. The distance law and the fringe-averaged image law only: the
  /// coherent law's fringes are finer than the points. Default on since session 17.
  struct Linearisation {
    bool sigma_points = true;
    double above_m = 0.15;  ///< [m], >= 0 (0 = every committed row)
  } linearisation;
  double wheel_sigma_mps = 0.1;     ///< wheel speed 1σ [m/s], > 0
  double compass_sigma_rad = 0.05;  ///< compass 1σ [rad], > 0
  bool use_wheel = true;
  bool use_compass = true;
  /// The compass's error that is fixed to the structure (steel, cables: docs/simulator.md
  /// "In-vehicle sensors"): a Gauss–Markov process in distance travelled, shared by consecutive
  /// readings, kept as a Schmidt-Kalman consider error beside the state (TightFilter's shared
  /// errors) so that 10 readings a second are not counted as 10 independent headings.
  /// compass_sigma_rad is then the readings' own (white) part. sigma_rad 0 = off. Default:
  /// the simulator's tunnel compass (2° over 10 m), as the gyro's noise is its gyro's.
  struct CompassDisturbance {
    double sigma_rad = 0.035;       ///< 1σ of the disturbance [rad], >= 0 (0 = off)
    double decorrelation_m = 10.0;  ///< its Gauss–Markov length in distance [m], > 0
  } compass_disturbance;
  /// GNSS fixes (gnss.csv): the first one starts the filter (no search), each one is a
  /// horizontal position row of σ sigma_h_m (the fix's, else gnss_sigma_m) on the vehicle
  /// centre (the GNSS antenna's lever arm is taken as zero).
  bool use_gnss = true;
  /// Odometry (odometry.csv): its speed is a wheel row (with the wheel-scale state, σ
  /// wheel_sigma_mps, zero velocity at ≤ wheel_threshold_mps) and its yaw rate the turn
  /// input whenever the IMU is older than imu_timeout_s (along-track acceleration then 0:
  /// the speed rows carry the speed).
  bool use_odometry = true;
  /// Ranges (ranges.csv): each is a distance row on its antenna's lever arm at its time, σ
  /// the record's sigma_m, else range_sigma_m; χ²-gated. They score the start search too.
  bool use_ranges = true;
  double range_sigma_m = 0.3;     ///< σ of a range that states none [m], > 0
  double gnss_sigma_m = 3.0;      ///< σ of a fix that states none [m], > 0
  double imu_timeout_s = 0.2;     ///< older IMU input is replaced by zero [s], > 0
  double vehicle_height_m = 0.0;  ///< ENU z of the vehicle centre when the road is unknown [m]
  /// Zero-velocity update: wheel below wheel_threshold_mps and |gyro z| below
  /// gyro_threshold_radps => speed 0 (σ sigma_mps) and yaw rate 0 (gyro bias observed).
  /// Without a live wheel, the IMU detector: filter speed below imu_speed_mps and the mean
  /// specific force along x (bias and grade removed) within
  /// imu_accel_mps2 and the mean yaw rate within gyro_threshold_radps of the bias over
  /// imu_window_s. While stopped, hold_rssi keeps RSSI rows off the position.
  struct ZeroVelocity {
    bool enabled = true;
    double wheel_threshold_mps = 0.01;   ///< [m/s], >= 0
    double gyro_threshold_radps = 0.02;  ///< [rad/s], >= 0
    double sigma_mps = 0.01;             ///< [m/s], > 0
    bool hold_rssi = true;
    bool imu_detector = true;
    double imu_speed_mps = 0.5;   ///< [m/s], > 0
    double imu_accel_mps2 = 0.1;  ///< [m/s²], > 0
    double imu_window_s = 0.5;    ///< [s], > 0
  } zero_velocity;
  tight::ProcessNoise process_noise;  ///< imu_rate_hz is taken from the dataset when stated
  /// Prior 1σ of the sensor error states.
  struct Biases {
    double gyro_bias_sigma_radps = 0.005;
    double accel_bias_sigma_mps2 = 0.05;
    double wheel_scale_sigma = 0.05;
    double compass_bias_sigma_rad = 0.1;
  } biases;
  /// A known start (`initial:` map): position given => no search.
  struct Initial {
    std::optional<Eigen::Vector2d> position;  ///< [m]
    std::optional<double> yaw;                ///< [rad]; unset: compass, else road heading
    double speed_mps = 0.0;
    double sigma_position_m = 1.0;
    double sigma_yaw_rad = 0.1;
    double sigma_speed_mps = 1.0;
  } initial;
  /// The start search (no initial position).
  struct Start {
    double window_s = 0.5;           ///< readings gathered before the hypotheses are laid [s]
    double station_step_m = 1.0;     ///< along-track spacing of the hypotheses [m]
    double lateral_step_m = 1.75;    ///< largest lateral spacing [m]
    double commit_log_ratio = 10.0;  ///< log-likelihood lead over the best distinct rival
    double min_time_s = 0.5;         ///< scored at least this long before committing [s]
    double prune_log_ratio = 30.0;   ///< hypotheses this far behind the best are dropped
    double separation_m = 1.5;       ///< rivals closer than this are the same hypothesis [m]
    double max_wait_s = 6.0;         ///< no commit by then: the search restarts [s]
    /// > 0: the search restarts only when it has also travelled this far (the leader's
    /// speed integrated between readings): its evidence grows with the tags passed, not
    /// with time, and a slow car (S's comprehensive drive: 2.2 m/s, 13 m in 6 s) restarted
    /// from a new grid of hundreds of hypotheses before it had passed two tag pairs [m],
    /// >= 0 (0 = max_wait_s alone).
    double max_wait_m = 0.0;
    /// > 0: a search whose leader leads its best distinct rival by at least this when a
    /// restart falls due is not restarted while it still does, for up to extend_s more: its
    /// evidence is growing toward commit_log_ratio, and a restart throws it away. S's straight
    /// tunnel (seed 1: one reader, 102 readings in 27 s) restarted four times and never gave
    /// a fix; its first search led by 9.4 when its restart fell due, the leader 0.5 m from
    /// the car, and reaches the margin 1 s later when it goes on. Default 5 since session 19
    /// (docs/methods/tight.md "Session 19") [log-likelihood], >= 0 (0 = restart at
    /// max_wait_s).
    double extend_lead = 5.0;
    double extend_s = 6.0;  ///< the longest such extension beyond max_wait_s [s], > 0
    /// > 0: the search also commits when one basin dominates: the hypotheses within
    /// basin_m of the leader (same heading and scale class) hold all but e^−commit_log_ratio
    /// of the bank's likelihood mass, and their spread is compact (the basin's moment-matched
    /// position σ ≤ basin_m / 3 on its widest axis). It commits the basin's moments — the
    /// members' weighted mean and covariance (their spread included) — not the leader: with
    /// sparse tags the likelihood is one broad hump, its leader never leads a neighbour
    /// separation_m away by the margin, and the search restarted and lost the track
    /// (S's clustered layout: no fix on any seed) [m], >= 0 (0 = the leader's lead only).
    double basin_m = 0.0;
    int max_hypotheses = 3000;  ///< cap (the station step is widened to fit)
    /// While searching, each RSSI / range row's variance gets |∂h/∂p|² widen_m² added: the
    /// change of the prediction across a grid cell, so a hypothesis up to a cell from the
    /// truth is not out-scored by one on a wrong interference fringe that happens to fit a
    /// sharp (σ ≈ 1 dB) likelihood better [m], >= 0 (0 = the rows' own σ).
    double widen_m = 0.0;
    /// > 0: with a wheel, every hypothesis is also laid at wheel scale ±scale_step (its
    /// speed moved so the wheel row still fits, scale 1σ = step / 2), and hypotheses half a
    /// step apart in scale are neither merged nor the same rival: the start commits only
    /// when the readings have told the speeds apart (a sparse tunnel's start can otherwise
    /// commit with a wheel scale several % off) [-], 0..0.2 (0 = the wheel's speed only).
    double scale_step = 0.0;
    /// > 0: at the start search's commit (and a re-search's, reopen_every_commit), the
    /// committed wheel scale is set back to 0 with this σ and no correlation, and the speed
    /// to the wheel's, σ the scale's share of it: the search's winner fitted its scale to a few
    /// seconds of readings (selected from thousands of rivals, so its σ_s is optimistic), and the
    /// committed filter's readings must then observe the scale themselves [-], 0..0.2 (0 = keep the
    /// winner's scale and covariance). Default 0.03: about the RMS of a wheel's scale error
    /// about 0 (the simulator's wheel: 3 % ± 1 %); measured in docs/methods/tight.md
    /// "Session 11" (better on the benchmark's tuning seeds and seeds 1–3 as a whole).
    double reopen_scale_sigma = 0.03;
    /// > 0: where the scale is reopened (the start's commit, a re-search's with
    /// reopen_every_commit), the heading is too — its mean kept, its σ this, uncorrelated —
    /// and the gyro bias set back to 0 ± biases.gyro_bias_sigma_radps: the search's winner
    /// fitted both to a few seconds of readings, selected from thousands of rivals [rad],
    /// 0..1 (0 = keep the winner's). Default 0.05 since session 18, with
    /// committed_q_yaw_rad2ps (docs/methods/tight.md "Session 18, part 3").
    double reopen_heading_sigma_rad = 0.05;
    /// > 0: the heading's model error (ProcessNoise::q_yaw_rad2ps) of a filter the search
    /// committed, from the commit on; the search's hypotheses keep process_noise's, whose
    /// headings come from a grid, and so does a known start (GNSS, `initial:`) [rad²/s],
    /// >= 0 (0 = process_noise's throughout). Default 1e-6 since session 18: a gyro-grade
    /// heading through an RFID outage (the 10 s outage drive 0.11 → 0.08 m on seeds 1–3).
    double committed_q_yaw_rad2ps = 1e-6;
    /// true: a re-search's commit (after a lost lock, TightOptions::Lock) reopens the wheel
    /// scale too (reopen_scale_sigma): the lost filter's scale, which the re-search's
    /// hypotheses inherit, is often what drove it off the track (it kept a speed that explained
    /// a wrong position), and carried into the new commit it drives that one off again.
    /// Default true since session 12 (docs/methods/tight.md "Session 12").
    bool reopen_every_commit = true;
    /// true (with image.fringe_averaging): the search's hypotheses score their rows with the
    /// fringe-averaged law too, each over its own covariance (its grid cell's), instead of
    /// the coherent law: a hypothesis a fringe off is then not scored as if a fringe decided
    /// it. About twice the search's cost on the presets. Default true since session 12
    /// (docs/methods/tight.md "Session 12").
    bool fringe_averaging = true;
    /// true (with fringe_averaging): each hypothesis' RSSI rows also carry, in their noise,
    /// the variance of the coherent law about the averaged one over the hypothesis' cell
    /// (tight_image.hpp, ImageValue::fringe_variance): what the averaging removed from the
    /// prediction is still in the reading, so on a sharp channel (σ ≈ 1 dB) a hypothesis
    /// nearest the truth is not out-scored by one a fringe off. Opt-in: measured in
    /// docs/methods/tight.md "Session 18" (the noise-free drive's wrong start and
    /// `song_straight_walls` seed 1's missing one fixed; worse on S's presets as a whole).
    bool fringe_variance = false;
    /// > 0: a start search (the first, or one after a failed re-search) commits only when
    /// its leader has led its best distinct rival by commit_log_ratio since a reading, and
    /// still does after readings of this many further distinct tags: a margin reached on
    /// the readings of one tag pass can be a chance fit among thousands of hypotheses (a
    /// sparse tunnel's start committed 4 m ahead at a 9 % wrong speed), a true lead grows
    /// with the next tags [tags], 0..20 (0 = commit when the margin is first reached).
    int confirm_tags = 0;
    /// > 0 (with a wheel): at the start search's commit the winner becomes a small bank of
    /// three scale hypotheses — wheel scale 0 and ±scale_bank_step, each σ_s = step / 2,
    /// the speed moved so the wheel row fits — fed every row after the commit, their
    /// log-likelihoods from the commit on: the first (scale 0) is the output until one
    /// leads both others by commit_log_ratio; only it is then kept (the output moves to
    /// it). A member whose scale and position converged onto a better one is dropped. The
    /// search selects a speed that fits a few seconds of readings, it does not observe the
    /// scale (docs/methods/tight.md "Session 11"); hundreds of metres after it, the
    /// readings do [-], 0..0.1 (0 = one committed filter).
    double scale_bank_step = 0.0;
    /// > 0 (with a road and a wheel): at the start search's commit the winner becomes a bank of
    /// 2 offset_bank_count + 1 position hypotheses moved along the road by k offset_bank_m
    /// (k = −count … count; the rest of the state and its covariance kept), each a full
    /// filter fed every row, their log-likelihoods from the commit on; the output is the
    /// leader, a member commit_log_ratio behind it is dropped, and one that converged onto
    /// a better one (within offset_bank_m / 4) is merged. The search's winner stands ahead of
    /// the truth or on a neighbouring fringe of the image law (λ/2 ≈ 0.35–0.5 m) on most
    /// drives, and a wrong speed then explains its readings (docs/methods/tight.md "Session
    /// 11"); the readings after the commit tell the offsets apart [m], 0..10 (0 = one
    /// committed filter). Not with scale_bank_step.
    double offset_bank_m = 0.0;
    int offset_bank_count = 1;  ///< members on each side of the winner, 1..5
    /// > 0: the offset bank is also laid across the road, at ±offset_bank_lateral_m (kept on
    /// the road: beyond the road-surface margin a member is not laid), every along-track
    /// offset × {−1, 0, +1} of it: a winner on a neighbouring lateral fringe [m], 0..5
    /// (0 = along-track only).
    double offset_bank_lateral_m = 0.0;
    /// > 0: every offset-bank member is also laid at wheel scale ±offset_bank_scale_step
    /// (σ_s = step / 2, the speed moved so the wheel row fits, as scale_bank_step): a member
    /// at the right position still runs at the committed speed [-], 0..0.1 (0 = the
    /// winner's scale only).
    double offset_bank_scale_step = 0.0;
  } start;
  /// Road-surface constraint (needs a road): the car stays on the road, so at every epoch a
  /// lateral offset beyond (half width − margin_m) is pulled back to it by a pseudo-
  /// measurement of σ sigma_m; heading_sigma_rad > 0 adds a soft prior that the car heads
  /// along the road (either direction) at every epoch.
  struct RoadConstraint {
    bool enabled = true;
    double margin_m = 0.6;
    double sigma_m = 0.2;
    double heading_sigma_rad = 0.1;
    /// > 0: the committed filter's heading prior is left out while the car turns against the
    /// road — the gyro's yaw rate, less its bias and the road's own turn (curvature × speed),
    /// beyond this — and for heading_release_s after: a lane change. Ten prior rows a second
    /// pinned the heading to the road's and the gyro's lane change was not followed (S's
    /// pattern 6 at 2.2 m/s, 0.4 rad off the road's heading: 6.2 m RMS, 1.6 m released).
    /// Default since session 19 (docs/methods/tight.md "Session 19, part 4") [rad/s], >= 0
    /// (0 = never left out).
    double heading_release_radps = 0.05;
    double heading_release_s = 1.5;  ///< how long after the turn the prior stays out [s], >= 0
    /// true: the road rows score a start hypothesis as readings do (sessions 1–11); false
    /// (default since session 12): as pseudo-measurements, their residual only
    /// (tight_filter.hpp, RowNoise::pseudo) — the hypotheses held at the road's edge were
    /// rewarded for it and won most of S's starts there.
    bool scored = false;
    /// true (default since session 14): the offset limit as an inequality — the offset's
    /// Gaussian truncated to the road (its moments as one row, tight::truncation_row) wherever
    /// a limit is within 4 σ, for the committed filter and every search hypothesis alike;
    /// false (sessions 1–13): the row "offset = limit" with sigma_m, beyond the limit only.
    bool truncated = true;
  } road_constraint;
  /// Site self-calibration (issue 14 item 6), offline: with `smooth: true`, after the drive
  /// the log-distance law (r1, n) is refitted to the readings against the *smoothed* antenna
  /// positions and the whole drive is run again with it, `passes` times (an EM loop over the
  /// law; no ground truth). 0 = off. Events are kept in memory for the re-runs.
  struct SelfCalibration {
    int passes = 0;  ///< 0..10
  } self_calibration;
  /// > 0: events are held this long and fed in time order, so a reading delayed or out of
  /// order by up to this much is processed where it belongs instead of being rejected as
  /// "time going backwards"; the estimates come this much later [s], 0..10. It is the event
  /// pipeline's window (PipelineOptions::reorder_window_s).
  double reorder_window_s = 0.0;
  /// Coasting limit [s] (PipelineOptions::max_coast_s): epochs this long after the last input
  /// of any kind are without fix until a tag reading, range or GNSS fix arrives; > 0.
  double max_coast_s = 10.0;
  bool smooth = false;          ///< fixed-interval RTS over the whole drive (output at finish)
  double smoother_lag_s = 0.0;  ///< > 0: fixed-lag smoothing, estimates delayed by the lag [s]
  /// Lock monitor (needs a road): `max_gated` χ²-gated RSSI rows of the committed filter
  /// within window_s mean it has lost the track (a wrong fringe or tag period of a multipath
  /// channel; a locked filter gates almost none), so the position is searched again around
  /// the estimate: stations within ±search_m every station_step_m × lateral positions
  /// across the road every ≤ lateral_step_m; speed, heading and sensor errors kept.
  struct Lock {
    int max_gated = 0;              ///< >= 0 (0 = off)
    double window_s = 2.0;          ///< [s], > 0
    double search_m = 3.0;          ///< [m], 0..50
    double station_step_m = 0.5;    ///< [m], > 0
    double lateral_step_m = 0.875;  ///< [m], > 0
    /// true: the re-search also carries the filter that lost the lock, whole (its state and
    /// covariance), as one more hypothesis; when it wins, it is committed as it was (its wheel
    /// scale not reopened): a burst of outliers trips the gated count as a lost lock does,
    /// and the re-search then found the track again only from a grid cell's σ (a fresh start
    /// of the covariance, off by a cell). Default true since session 13 (docs/methods/tight.md
    /// "Session 13, part 3": the outlier drive 0.28 → 0.24 m on the tuning seeds, 0.48 →
    /// 0.36 m on seeds 1–3, no other preset's mean changed).
    bool keep_held = true;
    /// true (with keep_held): the held filter is committed as it was unless the re-search's
    /// winner leads it by start.commit_log_ratio, as a distinct rival must be led; false
    /// (sessions 13–15): any lead won, so a winner 0.3 nats ahead and within the rivals'
    /// separation replaced it (its wheel scale reopened). Default true since session 16
    /// (docs/methods/tight.md "Session 16": the outlier drive's re-searches, the straight
    /// tunnel's false lost lock).
    bool held_until_beaten = true;
    /// true: a re-search that commits the held filter was a false alarm, and the share of
    /// the window's RSSI rows its burst had gated is learnt (the mean over false alarms: a
    /// channel's outlier rate); a burst then trips the monitor only when it also exceeds
    /// that share of the window's rows by three binomial σ. Until a false alarm, and on a
    /// channel without outliers, the count alone decides, as with false (sessions 8–15).
    /// Default true since session 16 (docs/methods/tight.md "Session 16": the outlier drive
    /// re-searched every ~2.6 s, availability 0.78).
    bool learn_outlier_share = true;
    /// Fringe scan (needs a road; scan_along_m > 0 turns it on), beside the gated count:
    /// every scan_every-th RSSI reading of the committed filter is also scored at fixed
    /// translations of its estimate — along-track within ±scan_along_m and across within
    /// ±scan_lateral_m, every scan_step_m — with the filter's innovation σ and the rows'
    /// Huber / gate cost, the costs forgotten with time constant scan_time_s. An offset
    /// whose cost falls scan_log_ratio below the estimate's moves the filter there: a wrong
    /// interference fringe, tag period or tag-pass edge is a translation of the track.
    /// +20 dB outliers trip the gated count but cost every offset alike.
    /// Default on since session 18 (docs/methods/tight.md "Session 18"): ±8 m every 0.5 m
    /// over 10 s, carrying the other states (scan_regress), without the veto, only while the
    /// position σ exceeds 0.15 m — S's sparse tunnels, where a filter a tag-pass edge off
    /// explains its readings with a wrong speed and does not come back (sessions 8–17: off,
    /// ±0.2 m steps over 2 s, position only, with the veto, on every reading).
    double scan_along_m = 8.0;     ///< [m], 0..10 (0 = off)
    double scan_step_m = 0.5;      ///< [m], > 0
    double scan_lateral_m = 0.0;   ///< [m], 0..5 (0 = along-track offsets only)
    double scan_time_s = 10.0;     ///< forgetting time constant [s], > 0
    double scan_log_ratio = 10.0;  ///< [nats], > 0
    int scan_every = 1;            ///< score every n-th RSSI reading (cost ∝ offsets / n), >= 1
    /// true: the scan's move carries the other states with the position, by their regression
    /// on it under P (TightFilter::shift_position): the speed and wheel scale that drove the
    /// filter off the track move back with it; false: the position alone (the speed that
    /// drove it off drives it off again).
    bool scan_regress = true;
    /// true: a gated burst that no offset of the scan explains better (and that gates under
    /// 15 % of the window's rows) is taken for outliers and does not re-search (sessions
    /// 8–17); false: the gated count with the learnt outlier share (learn_outlier_share)
    /// decides alone, as without the scan — an along-track scan cannot see a lock lost
    /// across the road, and its veto kept such a filter from its re-search.
    bool scan_veto = false;
    /// > 0: a reading is scored only while the committed filter's larger position 1σ exceeds
    /// this: a sure filter on a dense layout holds its track, and each scored reading costs
    /// one law evaluation per offset (33 by default) [m], >= 0 (0 = every scan_every-th
    /// reading).
    double scan_above_m = 0.15;
    /// > 0: the first RSSI reading after a gap longer than this in the committed filter's
    /// readings (an RFID outage) searches the position again as a gated burst does (dead
    /// reckoning through the gap can leave the filter beyond an interference fringe) [s],
    /// >= 0 (0 = off). Needs a road.
    double outage_s = 0.0;
  } lock;
  /// Packet screen (TightOptions::Outliers; packet_sigma > 0 turns it on): the committed
  /// filter holds the readings of one transmission (one tag, one time, several antennas);
  /// a reading whose normalised residual lies more than packet_sigma from the packet's
  /// median is left out ("rssi outlier within its packet") when at least min_rows readings
  /// have a residual and most of them agree. An outlier is one antenna's reading; a wrong
  /// lock moves the whole packet (nothing is screened, the lock monitor sees it).
  struct Outliers {
    double packet_sigma = 0.0;  ///< [σ of the innovation], >= 0 (0 = off)
    int min_rows = 3;           ///< >= 3
  } outliers;
  /// Errors the RSSI rows share (docs/methods/tight.md "Session 10"; tag_sigma > 0 turns
  /// it on): each tag's RSSI offset — its own r(1) and the law's model error at its
  /// geometry, common to every antenna's reading of it and to its next packets — is a
  /// Schmidt-Kalman consider state of the filter (tight::SharedError): its cross-covariance
  /// with the state is carried, its value never estimated, so the tag's readings count once
  /// for what they share. Opened at the tag's first reading, dropped after forget_m without
  /// one.
  struct Correlated {
    double tag_sigma = 0.0;            ///< 1σ of a tag's offset [dataset unit], >= 0 (0 = off)
    double tag_decorrelation_m = 0.0;  ///< Gauss–Markov length in distance [m], >= 0 (0 = constant)
    double forget_m = 20.0;            ///< [m] travelled without a reading of the tag, > 0
    /// The rows' own σ reduced so that a reading's total variance stays rssi_sigma²
    /// (the survey's residual σ already holds the tags' spread), floored at rssi_sigma / 2.
    bool split = false;
    /// Also in the start search's hypotheses (false: only the committed filter's rows).
    bool searching = true;
  } correlated;
  /// Lane HMM (needs a road).
  struct Lanes {
    bool enabled = true;
    double change_rate_per_s = 0.05;  ///< prior rate of changes to a neighbouring lane [1/s]
    /// Exponent on each epoch's emission: consecutive epochs share most of their evidence,
    /// so full-weight emissions would count it many times. In (0, 1].
    double emission_exponent = 0.3;
  } lanes;

  /// Throws tagnav::Error naming the field.
  void validate() const;
  /// Reads a YAML map (null = defaults); unknown keys throw tagnav::Error naming the key.
  [[nodiscard]] static TightOptions from_yaml(const YAML::Node& node);
};

/// The `tight` streaming estimator, on the event pipeline (event_pipeline.hpp): the pipeline
/// checks the events, holds the reorder window (TightOptions::reorder_window_s), resolves
/// tags and antennas and hands every reading over at its own reception time
/// (PipelineOptions::group_by_time false); tight's hooks run the start, the filter, the
/// epochs (on_epoch: the start search looks ahead and the smoothers delay the output) and,
/// at the end, the smoother and the self-calibration re-runs (on_finish).
class TightEstimator final : public EventPipeline {
 public:
  /// Throws tagnav::Error when the context has no tags or the RSSI law cannot be resolved.
  TightEstimator(const EstimatorContext& context, const TightOptions& options);
  ~TightEstimator() override;

  [[nodiscard]] std::string name() const override { return "tight"; }

  /// The RSSI law in use (after resolving options, ranging model and defaults).
  [[nodiscard]] const tight::RssiLaw& law() const;
  /// The RSSI σ of the rows: TightOptions::rssi_sigma, or the unit's default when that is 0
  /// [dataset unit].
  [[nodiscard]] double rssi_sigma() const;
  /// The image law in use (after self-calibration, the fitted one), or null when off.
  [[nodiscard]] const tight::ImageLaw* image_law() const;
  /// The committed filter, or null while searching (for tests and diagnostics).
  [[nodiscard]] const tight::TightFilter* filter() const;
  /// Hypotheses alive in the start search (0 once committed).
  [[nodiscard]] std::size_t hypotheses() const;
  /// Time of the commit, if it happened.
  [[nodiscard]] std::optional<double> commit_time() const;
  /// Re-searches opened after a lost lock, and those of them that committed the held filter
  /// (Lock::keep_held) (for tests and diagnostics).
  [[nodiscard]] std::pair<int, int> re_searches() const;
  /// RSSI rows predicted by sigma points so far (Linearisation; for tests and diagnostics).
  [[nodiscard]] long linearised_rows() const;

 private:
  struct Impl;

  // EventPipeline hooks.
  void on_received(const io::Event& event) override;
  void on_imu(const io::ImuRecord& imu) override;
  void on_odometry(const io::OdometryRecord& odometry) override;
  void on_group(const EventGroup& group) override;
  void on_epoch(double t, std::vector<Estimate>& out) override;
  void on_finish(std::vector<Estimate>& out) override;
  [[nodiscard]] std::string not_started_reason() const override;

  /// Site self-calibration (TightOptions::SelfCalibration): re-runs the drive with the law
  /// refitted to the smoothed track; `track` is the first pass's, replaced by the last's.
  void self_calibrate(std::vector<Estimate>& track);

  std::unique_ptr<Impl> impl_;
  TightOptions options_;
  std::vector<io::Event> events_;  ///< as received, for the self-calibration re-runs only
};

/// Registry factory.
[[nodiscard]] std::unique_ptr<Estimator> make_tight_estimator(const EstimatorContext& context,
                                                              const YAML::Node& config);

}  // namespace tagnav::estimators
