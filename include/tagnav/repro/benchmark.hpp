#pragma once
/// \file
/// `tagnav benchmark`: the accuracy yardstick (issue 13.3). Every method on every benchmark
/// preset (the paper presets and their fault / standstill / long-tunnel / dBm-start variants,
/// docs/scenarios.md) over several seeds, scored the same way, with the spread over seeds and
/// the worst seed. docs/accuracy.md holds the table; it is re-run with every estimator change.
///
/// Protocol of one (preset, seed) drive, the one `tagnav demo` follows: simulate the preset
/// with the seed; survey the site (repro/site_survey.hpp: S §6.1's protocol in the preset's
/// channel) and give the surveyed LS-SVM, its usable reach and its σ(d) to the ranging
/// methods (every method but togashi, which keeps T eq. (1), T's own calibration); run every
/// method with its defaults otherwise, with no initial state (no GNSS: every method starts
/// from the data); score the estimates while the vehicle centre is between the first and the
/// last tag station (where the road has tags: S's in-tunnel window, the whole course on
/// roads tagged end to end).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/io/dataset.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/experiment.hpp"

namespace YAML {
class Node;
}

namespace tagnav::repro {

struct SiteSurvey;

/// What to run.
/// A method configuration given to the benchmark: the method, where it came from (a file
/// name, for the report and the messages) and its YAML text (a map of the method's options).
/// Without a label it configures the method's own column (`--config METHOD=FILE`); with one it
/// is an extra column of that name beside the methods (`--variant LABEL=METHOD:FILE`), so that
/// an option and the default are scored on the same drives in one table.
struct MethodConfig {
  std::string method;
  std::string source;
  std::string yaml;
  std::string label;  ///< "" = the method's own column; else a variant column's name
};

struct BenchmarkOptions {
  /// Preset names (scenarios/NAME.yaml, embedded); empty = default_benchmark_presets().
  std::vector<std::string> presets;
  /// Method names (estimators registry); empty = every registered method.
  std::vector<std::string> methods;
  std::vector<std::uint64_t> seeds{1, 2, 3};  ///< simulation seeds, non-empty, no repeats
  unsigned threads = 2;                       ///< worker threads, >= 1
  /// Survey each drive's site for the ranging methods (the demo's protocol); false = every
  /// method ranges with its built-in default model.
  bool survey = true;
  /// Compute each drive's PCRB (bound/pcrb.hpp) for the bound and RMS/bound columns.
  bool bound = true;
  /// A user's options for some methods (`tagnav benchmark --config METHOD=FILE`), merged over
  /// the protocol's configuration (protocol_method_config): a key given here wins, maps are
  /// merged key by key, so `ranging: {max_range_m: 10}` keeps the survey's σ(d). Each is
  /// parsed per run (yaml-cpp nodes are not shared between the worker threads).
  std::vector<MethodConfig> method_configs;
  /// Called from the worker threads one call at a time: stage ("simulate song_straight_walls
  /// seed 2", "locate ...") and the fraction of the whole run done, in [0, 1].
  ReproProgress progress;
  /// Throws tagnav::Error naming the bad field: no seeds or a repeated one, threads 0, an
  /// unknown preset or method, a repeated preset or method; a method configuration for a
  /// method not in the run, given twice, or not a YAML map (its source and line); a variant of
  /// an unknown method, or whose label is empty of letters, a method's name or repeated.
  void validate() const;
};

/// The default preset set: the paper presets at the spacings and layouts the papers centre
/// on, the multi-lane road, the demo drive and every benchmark variant (noise-free, 30 % dead
/// tags, 5 % +20 dB outliers, 10 s RFID outage, 2 s IMU outage, stop-and-go, 1 and 2 km
/// tunnels, dBm start). Sized so that the default run stays within about 5 minutes on 2 cores
/// (docs/accuracy.md).
[[nodiscard]] std::vector<std::string> default_benchmark_presets();

/// Whether `method` ranges with the surveyed model in the protocol: every method but togashi,
/// and togashi too when the RSSI is not in dBm (T eq. (1) is a dBm law; S's 0-255 scale
/// needs a fitted model).
[[nodiscard]] bool protocol_uses_survey(const std::string& method, io::RssiUnit unit);
/// The configuration `method` gets in the demo/benchmark protocol: with a survey, the Song
/// methods (all but togashi) take its usable reach as their range limit and its σ(d) as R
/// (their common `ranging:` options, docs/methods/fusion-ekf.md); tight, when the survey
/// carries its fitted law (SiteSurveyOptions::tight_law, as the benchmark's does), gets that
/// law's config block (estimators::tight::survey_law_config) and its own range limit;
/// togashi and runs without a survey get an empty map (the method's defaults).
[[nodiscard]] YAML::Node protocol_method_config(const std::string& method,
                                                const SiteSurvey* survey);
/// The options map of a method configuration (an empty text is an empty map); throws
/// tagnav::Error with its source and line when it is not YAML or not a map.
[[nodiscard]] YAML::Node parse_method_config(const MethodConfig& config);
/// `over` merged into a copy of `base`: keys of `over` win; where both hold a map under a
/// key, the maps are merged the same way (sequences and scalars are replaced whole).
[[nodiscard]] YAML::Node merge_method_config(const YAML::Node& base, const YAML::Node& over);

/// One method on one drive.
struct BenchmarkRun {
  std::string preset;
  std::string method;
  std::uint64_t seed = 0;
  /// Non-empty when the method refused the drive (tagnav::Error, e.g. an input it cannot
  /// use): the message; the run then counts as without fix.
  std::string error;
  std::pair<double, double> window{0.0, 0.0};  ///< scored time span [s]
  std::size_t estimates = 0;                   ///< estimates the method gave
  std::size_t scored = 0;                      ///< estimates inside the window with truth
  std::size_t non_finite = 0;  ///< estimates with a non-finite position (never scored)
  // Scores over the window; NaN when nothing was scored (no fix at all).
  double rms_m = 0.0;          ///< horizontal RMS [m]
  double p95_m = 0.0;          ///< horizontal 95th percentile [m]
  double max_m = 0.0;          ///< horizontal maximum [m]
  double lateral_rms_m = 0.0;  ///< RMS of the cross-track error [m] (NaN without a road)
  double lateral_p95_m = 0.0;  ///< 95th percentile of |cross-track error| [m] (NaN: none)
  double lane_rate = 0.0;      ///< share of scored epochs in the true lane (NaN: no lanes)
  double availability = 0.0;   ///< fix availability in [0, 1] (eval::Metrics)
  /// Honesty of the reported horizontal covariance over the window (eval::Consistency):
  /// mean NEES (expected 2) and the share of truth inside the 95 % ellipse (expected 0.95);
  /// NaN when the method reports no covariance.
  double nees_mean = 0.0;
  double coverage_95 = 0.0;
  double run_time_s = 0.0;  ///< estimator processing time [s]
  double drive_s = 0.0;     ///< duration of the drive [s]
  /// The drive's posterior Cramér-Rao bound (bound/pcrb.hpp, the preset's own channel and
  /// sensors), RMS over the scored window of the filtering σ [m]; NaN when not computed.
  double bound_m = 0.0;             ///< horizontal
  double bound_cross_m = 0.0;       ///< cross-track
  double rms_over_bound = 0.0;      ///< rms_m / bound_m
  double lateral_over_bound = 0.0;  ///< lateral_rms_m / bound_cross_m
  /// Dead reckoning through the drive's GNSS gaps (eval/gnss_gaps.hpp, default options): the
  /// largest net error growth and the largest worst-point growth over its gaps [m / 100 m];
  /// NaN when the drive has no GNSS gap with a growth to state.
  double gap_growth_m_per_100m = 0.0;
  double gap_worst_m_per_100m = 0.0;
};

/// Mean and spread over seeds of one figure (NaN values are left out and counted apart).
struct SeedSpread {
  double mean = 0.0, min = 0.0, max = 0.0;
  double sd = 0.0;          ///< sample standard deviation (0 for one value)
  std::size_t count = 0;    ///< finite values summarised
  std::size_t missing = 0;  ///< NaN values (e.g. seeds without any fix)
};
/// Spread of `values` (NaN skipped; all-NaN or empty gives NaN mean/min/max/sd).
[[nodiscard]] SeedSpread seed_spread(const std::vector<double>& values);

/// One preset x method over the seeds.
struct BenchmarkCell {
  std::string preset;
  std::string method;
  SeedSpread rms_m, p95_m, lateral_rms_m, lane_rate, availability, run_time_s;
  SeedSpread nees_mean, coverage_95;
  SeedSpread bound_m, bound_cross_m, rms_over_bound, lateral_over_bound;
  SeedSpread gap_growth_m_per_100m, gap_worst_m_per_100m;  ///< NaN spread: no GNSS gap
  std::uint64_t worst_seed = 0;  ///< seed of the largest RMS (a seed without fix counts worst)
  double worst_rms_m = 0.0;      ///< its RMS (NaN when that seed has no fix)
  std::size_t non_finite = 0;    ///< non-finite estimates over all seeds
  std::string error;             ///< the first refusal message over the seeds ("" = none)
};

/// A whole benchmark.
struct BenchmarkResult {
  std::vector<std::string> presets;  ///< in run order
  /// Column names in run order: the methods, then the variants' labels (MethodConfig::label).
  std::vector<std::string> methods;
  std::vector<std::uint64_t> seeds;
  unsigned threads = 1;
  bool survey = true;
  bool bound = true;
  std::vector<MethodConfig> method_configs;  ///< as given (BenchmarkOptions)
  std::vector<BenchmarkRun> runs;            ///< preset-major, then seed, then method
  std::vector<BenchmarkCell> cells;          ///< preset-major, then method: presets x methods
  /// Per preset (aligned with `presets`): tags and the mean drive duration over seeds.
  std::vector<std::size_t> tags;
  std::vector<double> drive_s;
  double wall_time_s = 0.0;           ///< the whole run [s]
  std::vector<std::string> messages;  ///< e.g. drives whose bound could not be computed
};

/// Runs the benchmark (options.validate() first). Results do not depend on the number of
/// threads (each drive is simulated from its own seed; only run times vary).
[[nodiscard]] BenchmarkResult run_benchmark(const BenchmarkOptions& options);

/// The tables and figures of a result: table "benchmark" (one row per preset x method:
/// RMS mean, min..max and worst seed, p95, lateral RMS, lane rate, availability, bound,
/// RMS/bound, run time), table "benchmark_presets", when some drive has a GNSS gap table
/// "benchmark_gnss_gaps" (dead-reckoning growth per 100 m through the gaps), figures of RMS (and
/// RMS/bound) per preset and method with the min..max band.
[[nodiscard]] report::ExperimentReport benchmark_report(const BenchmarkResult& result);

/// Every number of the cells as one CSV table (one row per preset x method, mean/min/max/sd
/// columns), and every run as another (one row per preset x method x seed).
[[nodiscard]] report::Table benchmark_cells_table(const BenchmarkResult& result);
[[nodiscard]] report::Table benchmark_runs_table(const BenchmarkResult& result);

/// What write_benchmark_outputs wrote.
struct BenchmarkOutputs {
  std::vector<std::filesystem::path> files;
  std::vector<std::string> messages;  ///< e.g. SVGs skipped because gnuplot is missing
};

/// Writes into `dir` (created): README.md (the Markdown table, protocol and notes),
/// benchmark.csv (benchmark_cells_table), benchmark_runs.csv (benchmark_runs_table),
/// benchmark.html (self-contained, interactive), tables/ and figures/ (CSV, SVG via gnuplot).
/// Throws tagnav::Error on I/O failure.
BenchmarkOutputs write_benchmark_outputs(const BenchmarkResult& result,
                                         const std::filesystem::path& dir);

}  // namespace tagnav::repro
