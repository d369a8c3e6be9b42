#pragma once
/// \file
/// The building blocks of `reproduce togashi`: one simulated drive of a T experiment
/// (course x tag spacing x seed) and the `togashi` runs made on it. The drive is simulated
/// once; every estimator configuration an experiment needs runs on that same dataset (paired
/// comparisons: the configurations see the same tag phases, collisions and shadowing).

#include <cstdint>
#include <string>
#include <vector>

#include "tagnav/io/dataset.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::repro::togashi {

/// T Table II courses.
enum class Course { kMain, kBack };

/// One course at one tag spacing (T Table IV placement interval).
struct Drive {
  Course course = Course::kBack;
  double spacing_m = 1.0;
  bool noise_free = false;  ///< every noise source off (see without_noise)
  friend bool operator==(const Drive&, const Drive&) = default;
};

/// One estimator configuration run on a drive.
struct RunConfig {
  int antennas = 8;       ///< 8: T Table IV note b; 4: the corner antennas only (note a)
  double cutoff_m = 0.0;  ///< B of T Fig. 10 [m]; 0 = no cut-off
  friend bool operator==(const RunConfig&, const RunConfig&) = default;
};

/// One estimation epoch of a run.
struct EpochResult {
  double t = 0.0;  ///< epoch time [s]
  bool fix = false;
  double error_m = 0.0;  ///< horizontal error of C''(t_n) [m] (fix only)
  int packets = 0;       ///< decoded packets in (t - 1 s, t] (the received-signal count)
  bool end = false;      ///< first or last estimate of the run (T §IV-A excludes them)
};

/// Scores of one run.
struct RunResult {
  std::size_t epochs = 0;      ///< estimation epochs
  std::size_t fixes = 0;       ///< epochs with an estimate
  std::size_t scored = 0;      ///< estimates scored after excluding the first and last
  double mean_error_m = 0.0;   ///< T's "average localization error" (scored > 0 only)
  double max_error_m = 0.0;    ///< (scored > 0 only)
  double lane_rate = 0.0;      ///< share of scored epochs in the right lane
  double lateral_abs_m = 0.0;  ///< mean |lateral error| (scored > 0 only) [m]
  double along_bias_m = 0.0;   ///< mean signed along-track error, + = ahead (scored > 0) [m]
  std::vector<EpochResult> timeline;
};

/// All runs on one drive and seed.
struct DriveResult {
  std::vector<RunResult> runs;     ///< aligned with the configs passed to run_drive
  std::vector<int> packets_per_s;  ///< decoded packets in each 1 s interval of the drive
  std::size_t readings = 0;        ///< rfid.csv rows of the 8-antenna dataset
  double simulate_s = 0.0;         ///< wall time of sim::simulate [s]
  double estimate_s = 0.0;         ///< wall time of all estimator runs [s]
};

/// "main" / "back".
[[nodiscard]] std::string course_name(Course course);
/// The preset name of a drive, e.g. "togashi_back_0p25" (scenarios/make_presets.py).
[[nodiscard]] std::string preset_name(const Drive& drive);
/// The scenario with every noise source switched off: exact free-space RSSI (no shadowing,
/// fading, r(1) spread or quantisation), no packet collisions (air time 0), a perfect IMU.
/// What is left is the method's own error (T's method is not exact without noise).
[[nodiscard]] sim::Scenario without_noise(sim::Scenario scenario);
/// The drive's scenario (the embedded preset, without noise when the drive says so).
[[nodiscard]] sim::Scenario drive_scenario(const Drive& drive);

/// The dataset as a car with only `antennas` (indices into the dataset's antennas) would
/// record it: their lever arms and their readings, renumbered 0..n-1 in the given order.
/// The receiver decodes a packet when any antenna hears it, so the decoded packets of the
/// subset are those of the full car except for packets only the other antennas heard.
[[nodiscard]] io::Dataset keep_antennas(const io::Dataset& dataset,
                                        const std::vector<int>& antennas);

/// Decoded packets (distinct (time, tag) readings) in (t - interval, t].
[[nodiscard]] int packets_in_interval(const io::Dataset& dataset, double t, double interval_s);

/// Runs the `togashi` estimator with `config` on `dataset` (8 antennas, corners first as in
/// sim::antenna_preset("corners_midsides8")) and scores it against the ground truth.
[[nodiscard]] RunResult run_config(const io::Dataset& dataset, const RunConfig& config);

/// Simulates `drive` with `seed` and runs every config on it.
[[nodiscard]] DriveResult run_drive(const Drive& drive, std::uint64_t seed,
                                    const std::vector<RunConfig>& configs);
/// The same on an already built scenario (tests switch noise off).
[[nodiscard]] DriveResult run_scenario(const sim::Scenario& scenario, std::uint64_t seed,
                                       const std::vector<RunConfig>& configs);

}  // namespace tagnav::repro::togashi
