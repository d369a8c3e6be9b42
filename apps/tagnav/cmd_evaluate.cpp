// tagnav evaluate DIR ESTIMATES.csv: accuracy of a run against the dataset's ground truth
// (SPEC §5.1; the metrics live in tagnav::eval, this file only loads, calls and prints).

#include <charconv>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/eval/efficiency.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/eval/gnss_gaps.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::cli {
namespace {

struct EvaluateOptions {
  std::string dataset;
  std::string estimates;
  bool json = false;
  bool exclude_ends = false;
  std::vector<double> window;
  double max_gap_s = eval::MetricsOptions{}.max_truth_gap_s;  // --max-gap
  bool per_epoch = false;
  std::string bound_csv;  // --bound: a `tagnav bound -o` CSV; empty = computed when possible
  bool no_bound = false;
  double gnss_gap_s = eval::GnssGapOptions{}.min_gap_s;  // --gnss-gap
  std::optional<eval::Efficiency> efficiency;            // filled by run_evaluate
  std::string bound_source;
  std::vector<eval::GnssGapDrift> gnss_gaps;  // filled by run_evaluate
  bool has_gnss = false;
};

std::string number(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string json_stats(const eval::ErrorStats& stats) {
  if (stats.count == 0) return "null";
  return "{\"count\": " + std::to_string(stats.count) + ", \"rms\": " + number(stats.rms) +
         ", \"mean\": " + number(stats.mean) + ", \"median\": " + number(stats.median) +
         ", \"p95\": " + number(stats.p95) + ", \"max\": " + number(stats.max) + "}";
}

// Drift through each gap of the GNSS fixes (null when the dataset has no GNSS).
std::string json_gnss_gaps(const std::vector<eval::GnssGapDrift>& gaps, bool has_gnss) {
  if (!has_gnss) return "null";
  std::string out = "[";
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    const eval::GnssGapDrift& g = gaps[i];
    out += std::string(i == 0 ? "" : ", ") + "{\"t_begin_s\": " + number(g.t_begin_s) +
           ", \"t_end_s\": " + number(g.t_end_s) + ", \"distance_m\": " + number(g.distance_m) +
           ", \"epochs\": " + std::to_string(g.epochs) +
           ", \"error_begin_m\": " + number(g.error_begin_m) +
           ", \"error_end_m\": " + number(g.error_end_m) +
           ", \"error_max_m\": " + number(g.error_max_m) +
           ", \"growth_m_per_100m\": " + number(g.growth_m_per_100m) +
           ", \"worst_m_per_100m\": " + number(g.worst_m_per_100m) + "}";
  }
  return out + "]";
}

// NEES and 95 % ellipse coverage of the reported covariance (null when the method reports none).
std::string json_consistency(const eval::Consistency& c) {
  if (c.epochs == 0) return "null";
  return "{\"epochs\": " + std::to_string(c.epochs) + ", \"nees_mean\": " + number(c.nees_mean) +
         ", \"nees_median\": " + number(c.nees_median) +
         ", \"coverage_95\": " + number(c.coverage_95) + ", \"expected_coverage\": 0.95" +
         ", \"non_pd\": " + std::to_string(c.non_pd) + "}";
}

void print_json(const eval::Metrics& metrics, const EvaluateOptions& options, std::ostream& out) {
  out << "{\n  \"estimates\": " << metrics.estimates_total
      << ",\n  \"epochs_scored\": " << metrics.epochs_scored
      << ",\n  \"outside_truth\": " << metrics.outside_truth
      << ",\n  \"horizontal_m\": " << json_stats(metrics.horizontal)
      << ",\n  \"lateral_abs_m\": " << json_stats(metrics.lateral_abs)
      << ",\n  \"along_abs_m\": " << json_stats(metrics.along_abs) << ",\n  \"lateral_bias_m\": "
      << (metrics.lateral_abs.count ? number(metrics.lateral_bias_m) : "null")
      << ",\n  \"along_bias_m\": "
      << (metrics.along_abs.count ? number(metrics.along_bias_m) : "null")
      << ",\n  \"lane_epochs\": " << metrics.lane_epochs
      << ",\n  \"lane_rate\": " << (metrics.lane_epochs ? number(metrics.lane_rate) : "null")
      << ",\n  \"speed_abs_mps\": " << json_stats(metrics.speed_abs)
      << ",\n  \"yaw_abs_rad\": " << json_stats(metrics.yaw_abs)
      << ",\n  \"output_rate_hz\": " << number(metrics.output_rate_hz)
      << ",\n  \"expected_interval_s\": " << number(metrics.expected_interval_s)
      << ",\n  \"expected_epochs\": " << metrics.expected_epochs
      << ",\n  \"fix_availability\": " << number(metrics.fix_availability)
      << ",\n  \"epochs_without_signal\": " << metrics.epochs_without_signal
      << ",\n  \"consistency\": " << json_consistency(metrics.consistency)
      << ",\n  \"gnss_gaps\": " << json_gnss_gaps(options.gnss_gaps, options.has_gnss);
  if (options.per_epoch) {
    out << ",\n  \"per_epoch\": [";
    for (std::size_t i = 0; i < metrics.per_epoch.size(); ++i) {
      const auto& epoch = metrics.per_epoch[i];
      out << (i == 0 ? "\n    " : ",\n    ") << "{\"t\": " << number(epoch.t)
          << ", \"horizontal_m\": " << number(epoch.horizontal_m)
          << ", \"lateral_m\": " << (epoch.has_road ? number(epoch.lateral_m) : "null")
          << ", \"along_m\": " << (epoch.has_road ? number(epoch.along_m) : "null")
          << ", \"lane\": " << epoch.lane_estimated << ", \"lane_true\": " << epoch.lane_true
          << ", \"signals_used\": " << epoch.signals_used
          << ", \"nees\": " << (epoch.has_covariance ? number(epoch.nees) : "null") << "}";
    }
    out << (metrics.per_epoch.empty() ? "]" : "\n  ]");
  }
  if (options.efficiency && options.efficiency->valid()) {
    // RMS / PCRB (docs/bound.md): 1 = the best any unbiased estimator could do.
    const eval::Efficiency& e = *options.efficiency;
    std::string source;
    for (const char c : options.bound_source) {
      if (c == '"' || c == '\\') source += '\\';
      source += c;
    }
    out << ",\n  \"efficiency\": {\"bound_source\": \"" << source << "\", \"epochs\": " << e.epochs
        << ", \"rms_horizontal_m\": " << number(e.rms_horizontal_m)
        << ", \"bound_horizontal_m\": " << number(e.bound_horizontal_m)
        << ", \"ratio_horizontal\": " << number(e.ratio_horizontal)
        << ", \"smooth_bound_horizontal_m\": " << number(e.smooth_bound_horizontal_m)
        << ", \"smooth_ratio_horizontal\": " << number(e.smooth_ratio_horizontal)
        << ", \"cross_epochs\": " << e.cross_epochs
        << ", \"rms_cross_m\": " << (e.cross_epochs ? number(e.rms_cross_m) : "null")
        << ", \"bound_cross_m\": " << (e.cross_epochs ? number(e.bound_cross_m) : "null")
        << ", \"ratio_cross\": " << (e.cross_epochs ? number(e.ratio_cross) : "null") << "}";
  } else {
    out << ",\n  \"efficiency\": null";
  }
  out << "\n}\n";
}

std::string fixed(double value, int decimals) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(decimals) << value;
  return out.str();
}

void print_row(std::ostream& out, const std::string& name, const eval::ErrorStats& stats,
               const char* unit) {
  out << "  " << std::left << std::setw(16) << name;
  if (stats.count == 0) {
    out << "-\n";
    return;
  }
  out << std::right << std::setw(8) << fixed(stats.rms, 3) << std::setw(8) << fixed(stats.mean, 3)
      << std::setw(8) << fixed(stats.median, 3) << std::setw(8) << fixed(stats.p95, 3)
      << std::setw(8) << fixed(stats.max, 3) << "  " << unit << "  (n = " << stats.count << ")\n";
}

void print_text(const eval::Metrics& metrics, std::ostream& out) {
  out << "epochs: " << metrics.epochs_scored << " scored of " << metrics.estimates_total
      << " estimates";
  if (metrics.outside_truth > 0)
    out << " (" << metrics.outside_truth << " outside the ground truth)";
  out << "\n  " << std::left << std::setw(16) << "error" << std::right << std::setw(8) << "rms"
      << std::setw(8) << "mean" << std::setw(8) << "median" << std::setw(8) << "p95" << std::setw(8)
      << "max"
      << "\n";
  print_row(out, "horizontal", metrics.horizontal, "m");
  print_row(out, "|lateral|", metrics.lateral_abs, "m");
  print_row(out, "|along-track|", metrics.along_abs, "m");
  print_row(out, "|speed|", metrics.speed_abs, "m/s");
  print_row(out, "|yaw|", metrics.yaw_abs, "rad");
  if (metrics.lateral_abs.count > 0) {
    out << "bias: lateral " << fixed(metrics.lateral_bias_m, 3) << " m, along-track "
        << fixed(metrics.along_bias_m, 3) << " m\n";
  }
  if (metrics.lane_epochs > 0) {
    out << "lane recognition: " << fixed(100.0 * metrics.lane_rate, 1) << " % of "
        << metrics.lane_epochs << " epochs\n";
  } else {
    out << "lane recognition: - (no road or no true lane)\n";
  }
  out << "output rate: " << fixed(metrics.output_rate_hz, 3)
      << " Hz; fix availability: " << fixed(100.0 * metrics.fix_availability, 1) << " % ("
      << metrics.epochs_scored << " of " << metrics.expected_epochs << " expected at "
      << fixed(metrics.expected_interval_s, 3) << " s)\n";
  if (metrics.epochs_without_signal > 0) {
    out << "without an RFID signal: " << metrics.epochs_without_signal << " of "
        << metrics.epochs_scored << " scored epochs (signals_used = 0: predictions, no fix)\n";
  }
  const eval::Consistency& c = metrics.consistency;
  if (c.epochs > 0) {
    out << "consistency: truth inside the reported 95 % ellipse in "
        << fixed(100.0 * c.coverage_95, 1) << " % of " << c.epochs
        << " epochs (expected 95 %); NEES mean " << fixed(c.nees_mean, 2) << ", median "
        << fixed(c.nees_median, 2) << " (expected 2, 1.39)\n";
  } else {
    out << "consistency: - (no covariance reported)\n";
  }
}

void run_evaluate(const EvaluateOptions& options) {
  const io::Dataset dataset = io::read_dataset(options.dataset);
  if (dataset.groundtruth.empty()) {
    throw Error(options.dataset + "/groundtruth.csv", 0, "",
                "the dataset has no ground truth to evaluate against");
  }
  const std::vector<estimators::Estimate> estimates = eval::read_estimates_file(options.estimates);
  std::optional<geo::Road> road;
  if (dataset.meta.road) road.emplace(*dataset.meta.road);
  eval::MetricsOptions metrics_options;
  metrics_options.exclude_ends = options.exclude_ends;
  if (!(options.max_gap_s > 0.0) || !std::isfinite(options.max_gap_s)) {
    throw Error("", 0, "--max-gap", "expected a positive time [s]");
  }
  metrics_options.max_truth_gap_s = options.max_gap_s;
  if (!options.window.empty()) {
    if (options.window.size() != 2) throw Error("", 0, "--window", "expected two times T0 T1 [s]");
    metrics_options.window = std::make_pair(options.window[0], options.window[1]);
  }
  const eval::Metrics metrics =
      eval::evaluate(estimates, dataset.groundtruth, road ? &*road : nullptr, metrics_options);
  // Efficiency against the PCRB: from --bound, else computed from the dataset with the
  // documented defaults (docs/bound.md) when it has what the bound needs.
  EvaluateOptions printed = options;
  std::string bound_note;
  if (!options.no_bound) {
    std::optional<bound::BoundResult> bound;
    if (!options.bound_csv.empty()) {
      bound = bound::read_bound_csv(options.bound_csv);
      printed.bound_source = options.bound_csv;
    } else if (dataset.groundtruth.size() >= 2 && !dataset.meta.antennas.empty() &&
               !dataset.rfid.empty()) {
      try {
        bound = bound::compute_bound(dataset, bound::channel_information(dataset), {});
        printed.bound_source = "computed, dataset defaults";
      } catch (const Error& e) {
        bound_note = std::string("efficiency: - (bound not computed: ") + e.what() + ")\n";
      }
    }
    if (bound) printed.efficiency = eval::efficiency(metrics, *bound);
  }
  // Dead-reckoning drift through the GNSS gaps (tunnels, outages), when the drive has GNSS.
  eval::GnssGapOptions gap_options;
  gap_options.min_gap_s = options.gnss_gap_s;
  try {
    gap_options.validate();
  } catch (const Error&) {
    throw Error("", 0, "--gnss-gap", "expected a positive time [s]");
  }
  printed.has_gnss = !dataset.gnss.empty();
  printed.gnss_gaps = eval::gnss_gap_drift(metrics, dataset.groundtruth, dataset.gnss, gap_options);
  if (options.json) {
    print_json(metrics, printed, std::cout);
  } else {
    print_text(metrics, std::cout);
    for (const eval::GnssGapDrift& g : printed.gnss_gaps) {
      std::cout << "GNSS gap " << fixed(g.t_begin_s, 1) << "-" << fixed(g.t_end_s, 1) << " s ("
                << fixed(g.distance_m, 0) << " m, " << g.epochs << " epochs): error "
                << fixed(g.error_begin_m, 2) << " -> " << fixed(g.error_end_m, 2) << " m (max "
                << fixed(g.error_max_m, 2) << " m)";
      if (std::isfinite(g.growth_m_per_100m)) {
        std::cout << ", growth " << fixed(g.growth_m_per_100m, 2) << " m per 100 m (worst "
                  << fixed(g.worst_m_per_100m, 2) << ")";
      } else {
        std::cout << ", shorter than " << fixed(gap_options.min_distance_m, 0)
                  << " m: no growth rate";
      }
      std::cout << "\n";
    }
    if (printed.efficiency && printed.efficiency->valid()) {
      const eval::Efficiency& e = *printed.efficiency;
      std::cout << "efficiency (RMS / PCRB, bound " << printed.bound_source << ", " << e.epochs
                << " epochs): horizontal " << fixed(e.rms_horizontal_m, 3) << " / "
                << fixed(e.bound_horizontal_m, 3) << " m = " << fixed(e.ratio_horizontal, 2)
                << "x (smoothing bound " << fixed(e.smooth_bound_horizontal_m, 3)
                << " m: " << fixed(e.smooth_ratio_horizontal, 2) << "x)";
      if (e.cross_epochs > 0) {
        std::cout << "; cross-track " << fixed(e.rms_cross_m, 3) << " / "
                  << fixed(e.bound_cross_m, 3) << " m = " << fixed(e.ratio_cross, 2) << "x";
      }
      std::cout << "\n";
    } else if (!bound_note.empty()) {
      std::cout << bound_note;
    }
  }
}

}  // namespace

void add_evaluate_command(CLI::App& app, GlobalOptions& /*global*/) {
  auto options = std::make_shared<EvaluateOptions>();
  CLI::App* command = app.add_subcommand("evaluate",
                                         "Score estimates against the dataset's ground truth: "
                                         "horizontal error (RMS, mean, median, p95, "
                                         "max), lateral and along-track error, lane recognition "
                                         "rate, speed and yaw error, output rate "
                                         "and fix availability (SPEC §5.1).");
  command->add_option("DIR", options->dataset, "Dataset directory with groundtruth.csv")
      ->required();
  command->add_option("ESTIMATES", options->estimates, "Estimates CSV (tagnav locate -o)")
      ->required();
  command->add_flag("--json", options->json, "Print the metrics as JSON");
  command->add_flag("--exclude-ends", options->exclude_ends,
                    "Leave out the first and last estimate, as Togashi et al. do (T §IV-A)");
  command
      ->add_option("--window", options->window,
                   "Score only estimates with T0 <= t <= T1 [s] (Song: 7 68)")
      ->expected(2);
  command
      ->add_option("--max-gap", options->max_gap_s,
                   "Largest gap between the two truth samples around an estimate [s]: an "
                   "estimate inside a longer gap is not scored (a 1 Hz GNSS truth needs > 1)")
      ->capture_default_str();
  command->add_flag("--per-epoch", options->per_epoch, "With --json: also list every scored epoch");
  command->add_option(
      "--bound", options->bound_csv,
      "PCRB CSV (tagnav bound -o) for RMS / bound; default: computed from the "
      "dataset with docs/bound.md's defaults when it has ground truth and antennas");
  command->add_flag("--no-bound", options->no_bound, "Do not compute or print the efficiency");
  command
      ->add_option("--gnss-gap", options->gnss_gap_s,
                   "With GNSS in the dataset: two fixes further apart than this [s] are a gap "
                   "(tunnel, outage), scored for dead-reckoning drift: the error when the "
                   "fixes stop, when they return, at worst, and its growth per 100 m driven")
      ->capture_default_str();
  command->callback([options] { run_evaluate(*options); });
}

}  // namespace tagnav::cli
