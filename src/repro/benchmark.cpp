// `tagnav benchmark`: every method on every benchmark preset over several seeds, with the
// demo's protocol (include/tagnav/repro/benchmark.hpp). Two parallel phases: one job per
// (preset, seed) simulates the drive and surveys its site; one job per (preset, seed, method)
// runs and scores the method on it, so a slow method does not hold a whole drive's queue.
#include "tagnav/repro/benchmark.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <set>

#include "benchmark_drive.hpp"
#include "song_runs.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/gnss_gaps.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/repro/parallel.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/repro/site_survey.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Serialises the progress calls of the worker threads (BenchmarkOptions::progress).
class Progress {
 public:
  Progress(const ReproProgress& callback, std::size_t total) : callback_(callback), total_(total) {}
  void done(const std::string& stage) {
    const std::lock_guard lock(mutex_);
    ++done_;
    if (callback_ && total_ > 0) {
      callback_(stage, static_cast<double>(done_) / static_cast<double>(total_));
    }
  }

 private:
  const ReproProgress& callback_;
  std::size_t total_;
  std::size_t done_ = 0;
  std::mutex mutex_;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The time the vehicle centre spends between the first and the last tag station: S §6.3.1's
// in-tunnel window, derived as the Song reproduction derives it (song::in_tunnel_window).
std::pair<double, double> tagged_window(const io::Dataset& dataset, const geo::Road* road) {
  std::vector<double> truth_t, truth_station;
  double first = std::numeric_limits<double>::infinity();
  double last = -std::numeric_limits<double>::infinity();
  for (const auto& row : dataset.groundtruth) truth_t.push_back(row.t);
  if (road != nullptr) {
    for (const auto& tag : dataset.tags.tags()) {
      const double s = road->project(tag.position_enu).station_m;
      first = std::min(first, s);
      last = std::max(last, s);
    }
    for (const auto& row : dataset.groundtruth) {
      truth_station.push_back(road->project(row.position).station_m);
    }
  }
  return song::in_tunnel_window(truth_t, truth_station, first, last);
}

}  // namespace

namespace detail {

Drive simulate_drive(const sim::Scenario& scenario, const std::string& label, std::uint64_t seed,
                     bool survey, bool bound) {
  Drive drive;
  drive.preset = label;
  drive.seed = seed;
  drive.dataset = sim::simulate(scenario, seed);
  // A drive without tags (gnss_outage_dr) has nothing to range to: no survey, no law notes.
  if (survey && drive.dataset.tags.size() > 0) {
    SiteSurveyOptions options;
    options.tight_law = true;  // tight's own calibration from the same survey
    drive.survey = survey_site(scenario, seed, options);
  }
  const estimators::DatasetContext context(drive.dataset, nullptr);
  drive.window = tagged_window(drive.dataset, context.road());
  if (drive.dataset.groundtruth.size() >= 2) {
    drive.duration_s = drive.dataset.groundtruth.back().t - drive.dataset.groundtruth.front().t;
  }
  if (bound) {
    // The physical limit of this very drive (the readings it decoded, the preset's channel
    // and sensors), summarised over the window the methods are scored in.
    bound::BoundOptions options;
    options.summary_start_s = drive.window.first;
    options.summary_end_s = drive.window.second;
    try {
      const bound::BoundResult result =
          bound::compute_bound(drive.dataset, bound::channel_information(scenario), options);
      drive.bound_m = result.rms_horizontal_m;
      drive.bound_cross_m = result.rms_cross_m;
    } catch (const Error& error) {
      drive.bound_error = error.what();
    }
  }
  return drive;
}

namespace {
double ratio(double value, double bound) {
  return std::isfinite(value) && std::isfinite(bound) && bound > 0.0 ? value / bound : kNaN;
}
}  // namespace

BenchmarkRun run_one(const Drive& drive, const std::string& method, const MethodConfig* user) {
  const bool surveyed =
      drive.survey.has_value() && protocol_uses_survey(method, drive.dataset.meta.rssi_unit);
  const estimators::DatasetContext context(drive.dataset,
                                           surveyed ? drive.survey->model.get() : nullptr);
  YAML::Node config = protocol_method_config(method, drive.survey ? &*drive.survey : nullptr);
  if (user != nullptr) config = merge_method_config(config, parse_method_config(*user));
  BenchmarkRun out;
  out.preset = drive.preset;
  out.method = method;
  out.seed = drive.seed;
  out.window = drive.window;
  out.drive_s = drive.duration_s;
  out.bound_m = drive.bound_m;
  out.bound_cross_m = drive.bound_cross_m;
  out.rms_over_bound = out.lateral_over_bound = kNaN;
  estimators::RunResult run;
  try {
    run = estimators::run_method(method, config, drive.dataset, context);
  } catch (const Error& error) {
    // A method that cannot use this input (e.g. a ranging law for another RSSI unit) is a
    // result of the benchmark, not the end of it.
    out.error = error.what();
    out.rms_m = out.p95_m = out.max_m = out.lateral_rms_m = out.lateral_p95_m = out.lane_rate =
        out.nees_mean = out.coverage_95 = out.gap_growth_m_per_100m = out.gap_worst_m_per_100m =
            kNaN;
    return out;
  }
  out.estimates = run.estimates.size();
  out.run_time_s = run.wall_time_s;
  // A non-finite position is a failure the table must show, not an error the metrics should
  // average: counted here and left out of the scores.
  const auto bad = std::remove_if(
      run.estimates.begin(), run.estimates.end(),
      [](const estimators::Estimate& e) { return !std::isfinite(e.t) || !e.position.allFinite(); });
  out.non_finite = static_cast<std::size_t>(run.estimates.end() - bad);
  run.estimates.erase(bad, run.estimates.end());

  eval::MetricsOptions options;
  options.window = drive.window;
  const eval::Metrics m =
      eval::evaluate(run.estimates, drive.dataset.groundtruth, context.road(), options);
  out.scored = m.epochs_scored;
  const bool any = m.horizontal.count > 0;
  out.rms_m = any ? m.horizontal.rms : kNaN;
  out.p95_m = any ? m.horizontal.p95 : kNaN;
  out.max_m = any ? m.horizontal.max : kNaN;
  out.lateral_rms_m = m.lateral_abs.count > 0 ? m.lateral_abs.rms : kNaN;
  out.lateral_p95_m = m.lateral_abs.count > 0 ? m.lateral_abs.p95 : kNaN;
  out.lane_rate = m.lane_epochs > 0 ? m.lane_rate : kNaN;
  out.availability = m.fix_availability;
  const bool consistent = m.consistency.epochs > 0;
  out.nees_mean = consistent ? m.consistency.nees_mean : kNaN;
  out.coverage_95 = consistent ? m.consistency.coverage_95 : kNaN;
  out.rms_over_bound = ratio(out.rms_m, out.bound_m);
  out.lateral_over_bound = ratio(out.lateral_rms_m, out.bound_cross_m);
  // Issue 14's dead-reckoning figure, where the drive has GNSS gaps (gnss_outage_dr): the
  // largest growth over the gaps (NaN stays NaN until a gap states one).
  out.gap_growth_m_per_100m = out.gap_worst_m_per_100m = kNaN;
  auto keep_larger = [](double& kept, double value) {
    if (std::isfinite(value) && (std::isnan(kept) || value > kept)) kept = value;
  };
  for (const eval::GnssGapDrift& gap :
       eval::gnss_gap_drift(m, drive.dataset.groundtruth, drive.dataset.gnss)) {
    keep_larger(out.gap_growth_m_per_100m, gap.growth_m_per_100m);
    keep_larger(out.gap_worst_m_per_100m, gap.worst_m_per_100m);
  }
  return out;
}

}  // namespace detail

namespace {

using detail::Drive;

template <typename F>
SeedSpread spread_of(const std::vector<const BenchmarkRun*>& runs, F&& value) {
  std::vector<double> values;
  values.reserve(runs.size());
  for (const BenchmarkRun* run : runs) values.push_back(value(*run));
  return seed_spread(values);
}

BenchmarkCell make_cell(const std::string& preset, const std::string& method,
                        const std::vector<const BenchmarkRun*>& runs) {
  BenchmarkCell cell;
  cell.preset = preset;
  cell.method = method;
  cell.rms_m = spread_of(runs, [](const BenchmarkRun& r) { return r.rms_m; });
  cell.p95_m = spread_of(runs, [](const BenchmarkRun& r) { return r.p95_m; });
  cell.lateral_rms_m = spread_of(runs, [](const BenchmarkRun& r) { return r.lateral_rms_m; });
  cell.lane_rate = spread_of(runs, [](const BenchmarkRun& r) { return r.lane_rate; });
  cell.availability = spread_of(runs, [](const BenchmarkRun& r) { return r.availability; });
  cell.run_time_s = spread_of(runs, [](const BenchmarkRun& r) { return r.run_time_s; });
  cell.nees_mean = spread_of(runs, [](const BenchmarkRun& r) { return r.nees_mean; });
  cell.coverage_95 = spread_of(runs, [](const BenchmarkRun& r) { return r.coverage_95; });
  cell.bound_m = spread_of(runs, [](const BenchmarkRun& r) { return r.bound_m; });
  cell.bound_cross_m = spread_of(runs, [](const BenchmarkRun& r) { return r.bound_cross_m; });
  cell.rms_over_bound = spread_of(runs, [](const BenchmarkRun& r) { return r.rms_over_bound; });
  cell.lateral_over_bound =
      spread_of(runs, [](const BenchmarkRun& r) { return r.lateral_over_bound; });
  cell.gap_growth_m_per_100m =
      spread_of(runs, [](const BenchmarkRun& r) { return r.gap_growth_m_per_100m; });
  cell.gap_worst_m_per_100m =
      spread_of(runs, [](const BenchmarkRun& r) { return r.gap_worst_m_per_100m; });
  // Worst seed: a seed without any fix is worse than any finite RMS.
  const BenchmarkRun* worst = nullptr;
  for (const BenchmarkRun* run : runs) {
    cell.non_finite += run->non_finite;
    if (cell.error.empty()) cell.error = run->error;
    const bool run_missing = !std::isfinite(run->rms_m);
    const bool worst_missing = worst != nullptr && !std::isfinite(worst->rms_m);
    if (worst == nullptr || (run_missing && !worst_missing) ||
        (!run_missing && !worst_missing && run->rms_m > worst->rms_m)) {
      worst = run;
    }
  }
  if (worst != nullptr) {
    cell.worst_seed = worst->seed;
    cell.worst_rms_m = worst->rms_m;
  }
  return cell;
}

void check_unique(const std::vector<std::string>& names, const char* field) {
  std::set<std::string> seen;
  for (const auto& name : names) {
    if (!seen.insert(name).second) throw Error("", 0, field, "'" + name + "' is given twice");
  }
}

}  // namespace

YAML::Node parse_method_config(const MethodConfig& config) {
  YAML::Node node;
  try {
    node = YAML::Load(config.yaml);
  } catch (const YAML::Exception& e) {
    throw Error(config.source, static_cast<std::size_t>(e.mark.line + 1), "", e.msg);
  }
  if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
  if (!node.IsMap()) {
    throw Error(config.source, 1, "",
                "a configuration of '" + config.method + "' must be a YAML map of its options");
  }
  return node;
}

YAML::Node merge_method_config(const YAML::Node& base, const YAML::Node& over) {
  YAML::Node merged = YAML::Clone(base);
  if (!merged.IsMap()) merged = YAML::Node(YAML::NodeType::Map);
  for (const auto& entry : over) {
    // Plain keys only, as every option reader requires; another key is left for the method's
    // reader to refuse with its line.
    if (!entry.first.IsScalar()) {
      merged.force_insert(YAML::Clone(entry.first), YAML::Clone(entry.second));
      continue;
    }
    const std::string key = entry.first.Scalar();
    const YAML::Node existing = merged[key];
    merged[key] = existing.IsMap() && entry.second.IsMap()
                      ? merge_method_config(existing, entry.second)
                      : YAML::Clone(entry.second);
  }
  return merged;
}

void BenchmarkOptions::validate() const {
  if (seeds.empty()) throw Error("", 0, "seeds", "at least one seed is needed");
  std::set<std::uint64_t> unique_seeds(seeds.begin(), seeds.end());
  if (unique_seeds.size() != seeds.size())
    throw Error("", 0, "seeds", "a seed is given twice (each seed is one drive)");
  if (threads == 0) throw Error("", 0, "threads", "must be >= 1");
  check_unique(presets, "presets");
  check_unique(methods, "methods");
  const auto known_presets = preset_names();
  for (const auto& preset : presets) {
    if (std::find(known_presets.begin(), known_presets.end(), preset) == known_presets.end()) {
      throw Error("", 0, "presets",
                  "unknown preset '" + preset + "' (`tagnav benchmark --list` lists them)");
    }
  }
  const auto known_methods = estimators::method_names();
  for (const auto& method : methods) {
    if (std::find(known_methods.begin(), known_methods.end(), method) == known_methods.end()) {
      std::string list;
      for (const auto& m : known_methods) list += (list.empty() ? "" : ", ") + m;
      throw Error("", 0, "methods", "unknown method '" + method + "' (known: " + list + ")");
    }
  }
  std::set<std::string> configured, labels;
  for (const auto& config : method_configs) {
    if (!config.label.empty()) {
      if (std::find(known_methods.begin(), known_methods.end(), config.method) ==
          known_methods.end()) {
        throw Error(
            config.source, 0, "variant",
            "'" + config.label + "' is a variant of the unknown method '" + config.method + "'");
      }
      if (std::find(known_methods.begin(), known_methods.end(), config.label) !=
              known_methods.end() ||
          !labels.insert(config.label).second) {
        throw Error(config.source, 0, "variant",
                    "the label '" + config.label +
                        "' is a method's name or another variant's: give each column its own");
      }
      (void)parse_method_config(config);
      continue;
    }
    const auto& run = methods.empty() ? known_methods : methods;
    if (std::find(run.begin(), run.end(), config.method) == run.end()) {
      throw Error(config.source, 0, "config",
                  "a configuration for '" + config.method + "', which this run does not include");
    }
    if (!configured.insert(config.method).second) {
      throw Error(config.source, 0, "config",
                  "a second configuration for '" + config.method + "' (one per method)");
    }
    (void)parse_method_config(config);  // a malformed file is refused before any drive runs
  }
}

std::vector<std::string> default_benchmark_presets() {
  return {
      // T (Tables II-IV): both courses at 0.5 m, the main street at 2 m, 8 antennas.
      "togashi_main_0p5",
      "togashi_main_2",
      "togashi_back_0p5",
      "togashi_main_0p5_noise_free",
      "togashi_main_0p5_stop_and_go",
      // S (Fig. 8): the straight tunnel in both layouts, the comprehensive tunnel, dBm start.
      "song_straight_walls",
      "song_straight_clustered",
      "song_comprehensive_walls",
      "song_straight_walls_dbm_start",
      // Beyond the papers: three lanes, the demo drive and its fault variants, long tunnels.
      "multilane_lane_changes",
      "default",
      "default_noise_free",
      "default_dead_tags_30",
      "default_outliers_5pct_20db",
      "default_rfid_outage_10s",
      "default_imu_outage_2s",
      "default_stop_and_go",
      "tunnel_straight_1km",
      "tunnel_curved_2km",
      // Issue 14's dead-reckoning target: GNSS, then 600 m without GNSS or tags.
      "gnss_outage_dr",
  };
}

bool protocol_uses_survey(const std::string& method, io::RssiUnit unit) {
  return method != "togashi" || unit != io::RssiUnit::kDbm;
}

YAML::Node protocol_method_config(const std::string& method, const SiteSurvey* survey) {
  YAML::Node config(YAML::NodeType::Map);
  if (survey == nullptr || method == "togashi") return config;
  // tight is calibrated as its docs say: its RSSI law fitted to the survey's readings (the
  // image law where the survey's residuals call for it), its own range limit.
  if (method == "tight" && survey->tight_law) {
    return estimators::tight::survey_law_config(*survey->tight_law);
  }
  config["ranging"]["max_range_m"] = survey->usable_range_m;
  config["ranging"]["sigma_from_model"] = true;
  return config;
}

SeedSpread seed_spread(const std::vector<double>& values) {
  SeedSpread s;
  std::vector<double> finite;
  for (const double v : values) {
    if (std::isfinite(v)) {
      finite.push_back(v);
    } else {
      ++s.missing;
    }
  }
  s.count = finite.size();
  if (finite.empty()) {
    s.mean = s.min = s.max = s.sd = kNaN;
    return s;
  }
  const double n = static_cast<double>(finite.size());
  s.mean = std::accumulate(finite.begin(), finite.end(), 0.0) / n;
  s.min = *std::min_element(finite.begin(), finite.end());
  s.max = *std::max_element(finite.begin(), finite.end());
  double sum2 = 0.0;
  for (const double v : finite) sum2 += (v - s.mean) * (v - s.mean);
  s.sd = finite.size() > 1 ? std::sqrt(sum2 / (n - 1.0)) : 0.0;
  return s;
}

namespace {
// A mistyped option in a user's configuration is the user's error, not a result of every
// run: refused once, before phase 2, naming the file. A drive the method refuses with the
// protocol's own configuration too is left to the runs (a result, as without --config).
void check_user_config(const detail::Drive& drive, const MethodConfig& config) {
  const bool surveyed =
      drive.survey.has_value() && protocol_uses_survey(config.method, drive.dataset.meta.rssi_unit);
  const estimators::DatasetContext context(drive.dataset,
                                           surveyed ? drive.survey->model.get() : nullptr);
  const YAML::Node protocol =
      protocol_method_config(config.method, drive.survey ? &*drive.survey : nullptr);
  try {
    (void)estimators::make_estimator(config.method, context.context(), protocol);
  } catch (const Error&) {
    return;
  }
  try {
    (void)estimators::make_estimator(config.method, context.context(),
                                     merge_method_config(protocol, parse_method_config(config)));
  } catch (const Error& error) {
    throw Error(config.source, 0, "config", "'" + config.method + "': " + error.what());
  }
}
}  // namespace

BenchmarkResult run_benchmark(const BenchmarkOptions& options) {
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  BenchmarkResult result;
  result.presets = options.presets.empty() ? default_benchmark_presets() : options.presets;
  result.methods = options.methods.empty() ? estimators::method_names() : options.methods;
  // The columns: each method (with its --config, if any), then each variant.
  std::vector<std::string> column_method = result.methods;
  std::vector<const MethodConfig*> user_config(result.methods.size(), nullptr);
  for (const MethodConfig& config : options.method_configs) {
    if (config.label.empty()) {
      const auto m = static_cast<std::size_t>(
          std::find(result.methods.begin(), result.methods.end(), config.method) -
          result.methods.begin());
      user_config[m] = &config;
    } else {
      result.methods.push_back(config.label);
      column_method.push_back(config.method);
      user_config.push_back(&config);
    }
  }
  result.seeds = options.seeds;
  result.threads = options.threads;
  result.survey = options.survey;
  result.bound = options.bound;
  const std::size_t n_presets = result.presets.size();
  const std::size_t n_seeds = result.seeds.size();
  const std::size_t n_methods = result.methods.size();

  Progress progress(options.progress, n_presets * n_seeds * (1 + n_methods));
  // Phase 1: the drives.
  std::vector<Drive> drives(n_presets * n_seeds);
  parallel_for(drives.size(), options.threads, [&](std::size_t i) {
    const std::string& preset = result.presets[i / n_seeds];
    const std::uint64_t seed = result.seeds[i % n_seeds];
    drives[i] = detail::simulate_drive(preset_scenario(preset), preset, seed, options.survey,
                                       options.bound);
    progress.done("simulate " + preset + " seed " + std::to_string(seed));
  });
  result.method_configs = options.method_configs;
  for (const MethodConfig& config : options.method_configs) {
    if (!drives.empty()) check_user_config(drives.front(), config);
  }
  // Phase 2: every method on every drive.
  result.runs.resize(drives.size() * n_methods);
  parallel_for(result.runs.size(), options.threads, [&](std::size_t i) {
    const Drive& drive = drives[i / n_methods];
    const std::string& label = result.methods[i % n_methods];
    result.runs[i] =
        detail::run_one(drive, column_method[i % n_methods], user_config[i % n_methods]);
    result.runs[i].method = label;
    progress.done(label + " on " + drive.preset + " seed " + std::to_string(drive.seed));
  });

  const bool tight_runs =
      std::find(column_method.begin(), column_method.end(), "tight") != column_method.end();
  for (const Drive& drive : drives) {
    if (tight_runs && drive.survey && drive.survey->tight_law) {
      const estimators::tight::SurveyLaw& law = *drive.survey->tight_law;
      char line[160];
      if (law.image_chosen) {
        std::snprintf(line, sizeof line, "r1 %.4g, walls %.3f, floor %.3f, ceiling %.3f",
                      law.image->r1, law.image->wall_reflection, law.image->floor_reflection,
                      law.image->ceiling_reflection);
      } else {
        std::snprintf(line, sizeof line, "r1 %.4g, n %.3f", law.distance.r1, law.distance.exponent);
      }
      result.messages.push_back("tight's law for " + drive.preset + " seed " +
                                std::to_string(drive.seed) + " (" + line + "): " + law.reason);
    }
    if (!drive.bound_error.empty()) {
      result.messages.push_back("no bound for " + drive.preset + " seed " +
                                std::to_string(drive.seed) + ": " + drive.bound_error);
    }
  }
  for (std::size_t p = 0; p < n_presets; ++p) {
    result.tags.push_back(drives[p * n_seeds].dataset.tags.size());
    double duration = 0.0;
    for (std::size_t s = 0; s < n_seeds; ++s) duration += drives[p * n_seeds + s].duration_s;
    result.drive_s.push_back(duration / static_cast<double>(n_seeds));
    for (std::size_t m = 0; m < n_methods; ++m) {
      std::vector<const BenchmarkRun*> runs;
      for (std::size_t s = 0; s < n_seeds; ++s) {
        runs.push_back(&result.runs[(p * n_seeds + s) * n_methods + m]);
      }
      result.cells.push_back(make_cell(result.presets[p], result.methods[m], runs));
    }
  }
  result.wall_time_s = seconds_since(start);
  return result;
}

}  // namespace tagnav::repro
