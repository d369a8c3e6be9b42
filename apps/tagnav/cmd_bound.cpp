// tagnav bound SCENARIO.yaml | DATASET [--config C] [--seed S] [-o bound.csv] [--json]:
// the posterior Cramér-Rao bound of a drive (docs/bound.md). A scenario is simulated first
// (same seed semantics as `tagnav simulate`) and bounded with its own channel and sensors; a
// dataset directory is bounded with the documented defaults, overridden by --config.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::cli {
namespace {

struct BoundCommandOptions {
  std::string input;
  std::string config;
  std::string output;
  std::optional<std::uint64_t> seed;
  std::vector<double> window;
  std::vector<std::string> without;
  bound::BoundOptions bound;
  bool json = false;
  bool quiet = false;
  bool expected = false;
};

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;  // paths and names: drop controls
    out += c;
  }
  return out + "\"";
}

void print_summary(const bound::BoundResult& r, const std::string& input,
                   std::optional<std::uint64_t> seed, const BoundCommandOptions& options,
                   double window_start, double window_end) {
  if (options.json) {
    std::printf(
        "{\"input\": %s, \"seed\": %s, \"source\": %s, \"epochs\": %zu, "
        "\"window_s\": [%.6g, %.6g],\n \"filtering\": {\"rms_along_m\": %.6g, \"rms_cross_m\": "
        "%.6g, \"rms_horizontal_m\": %.6g},\n \"smoothing\": {\"rms_along_m\": %.6g, "
        "\"rms_cross_m\": %.6g, \"rms_horizontal_m\": %.6g},\n \"reading\": {\"sigma_eq_db\": "
        "%.6g, \"fisher_per_db2\": %.6g, \"gaussian_sigma_db\": %.6g, \"used\": %zu, "
        "\"skipped\": %zu}, \"gnss_fixes_used\": %zu, \"output\": %s}\n",
        json_string(input).c_str(), seed ? std::to_string(*seed).c_str() : "null",
        json_string(r.source).c_str(), r.epochs.size(), window_start, window_end, r.rms_along_m,
        r.rms_cross_m, r.rms_horizontal_m, r.smooth_rms_along_m, r.smooth_rms_cross_m,
        r.smooth_rms_horizontal_m, r.reading.sigma_eq_db, r.reading.fisher_per_db2,
        r.reading.gaussian_sigma_db, r.readings_used, r.readings_skipped, r.gnss_fixes_used,
        options.output.empty() ? "null" : json_string(options.output).c_str());
    return;
  }
  std::printf("PCRB of %s (%s%s), %zu epochs over %.6g-%.6g s\n", input.c_str(), r.source.c_str(),
              seed ? (", seed " + std::to_string(*seed)).c_str() : "", r.epochs.size(),
              window_start, window_end);
  std::printf(
      "  reading information: sigma_eq %.3f dB (Gaussian part %.3f dB), %zu readings "
      "used, %zu skipped\n",
      r.reading.sigma_eq_db, r.reading.gaussian_sigma_db, r.readings_used, r.readings_skipped);
  if (r.gnss_fixes_used > 0) std::printf("  GNSS: %zu fixes used\n", r.gnss_fixes_used);
  std::printf("  %-10s %10s %10s %14s\n", "RMS sigma", "along [m]", "cross [m]", "horizontal [m]");
  std::printf("  %-10s %10.3f %10.3f %14.3f\n", "filtering", r.rms_along_m, r.rms_cross_m,
              r.rms_horizontal_m);
  std::printf("  %-10s %10.3f %10.3f %14.3f\n", "smoothing", r.smooth_rms_along_m,
              r.smooth_rms_cross_m, r.smooth_rms_horizontal_m);
  if (!options.output.empty()) std::printf("wrote %s\n", options.output.c_str());
}

void run_bound(BoundCommandOptions& options, const GlobalOptions& global) {
  if (!options.window.empty()) {
    if (options.window.size() != 2 || !(options.window[1] > options.window[0])) {
      throw Error("", 0, "--window", "expected START END in seconds with END > START");
    }
    options.bound.summary_start_s = options.window[0];
    options.bound.summary_end_s = options.window[1];
  }
  for (const auto& sensor : options.without) {
    if (sensor == "rfid") options.bound.use_rfid = false;
    if (sensor == "imu") options.bound.use_imu = false;
    if (sensor == "wheel") options.bound.use_wheel = false;
    if (sensor == "compass") options.bound.use_compass = false;
    if (sensor == "gnss") options.bound.use_gnss = false;
  }
  options.bound.validate();
  Progress progress(global.quiet || options.quiet, "bound");
  const bound::ProgressCallback callback = [&](std::string_view stage, double fraction) {
    progress.update(fraction, std::string(stage));
  };
  io::Dataset dataset;
  bound::ChannelInformation information;
  std::optional<std::uint64_t> seed;
  if (std::filesystem::is_directory(options.input)) {
    if (options.seed) throw Error("", 0, "--seed", "--seed only applies to a scenario file");
    dataset = io::read_dataset(options.input);
    information = bound::channel_information(dataset);
  } else {
    const sim::Scenario scenario = sim::load_scenario(options.input);
    seed = options.seed.value_or(scenario.seed);
    if (options.expected) {
      if (!options.config.empty()) {
        throw Error("", 0, "--config", "--expected uses the scenario's own channel and sensors");
      }
      const bound::BoundResult result =
          bound::compute_expected_bound(scenario, *seed, options.bound, callback);
      progress.done();
      if (!options.output.empty()) bound::write_bound_csv(result, options.output);
      double start = result.epochs.empty() ? 0.0 : result.epochs.front().t;
      double end = result.epochs.empty() ? 0.0 : result.epochs.back().t;
      if (options.bound.summary_end_s >= options.bound.summary_start_s) {
        start = std::max(start, options.bound.summary_start_s);
        end = std::min(end, options.bound.summary_end_s);
      }
      print_summary(result, options.input, seed, options, start, end);
      return;
    }
    dataset = sim::simulate(scenario, *seed, [&](std::string_view, double fraction) {
      progress.update(fraction, "simulate");
    });
    information = bound::channel_information(scenario);
  }
  if (!options.config.empty()) {
    information = bound::read_channel_information(options.config, information);
  }
  const bound::BoundResult result =
      bound::compute_bound(dataset, information, options.bound, callback);
  progress.done();
  if (!options.output.empty()) bound::write_bound_csv(result, options.output);
  double start = result.epochs.empty() ? 0.0 : result.epochs.front().t;
  double end = result.epochs.empty() ? 0.0 : result.epochs.back().t;
  if (options.bound.summary_end_s >= options.bound.summary_start_s) {
    start = std::max(start, options.bound.summary_start_s);
    end = std::min(end, options.bound.summary_end_s);
  }
  print_summary(result, options.input, seed, options, start, end);
}

}  // namespace

void add_bound_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<BoundCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "bound",
      "Posterior Cramer-Rao bound of a drive (docs/bound.md): the best 1-sigma position error\n"
      "any estimator with the same tags, antennas, readings and sensors could reach, per\n"
      "epoch, along-track / cross-track / horizontal, filtering and smoothing.");
  command
      ->add_option("INPUT", options->input,
                   "Scenario YAML (simulated first) or dataset directory (needs groundtruth.csv)")
      ->required();
  command->add_option("--config", options->config,
                      "YAML with channel: / sensors: maps (scenario keys) and r1_known, "
                      "overriding the scenario's or the dataset defaults");
  command->add_option("--seed", options->seed, "Scenario only: random seed (default: its seed)");
  command->add_option("-o,--output", options->output, "Per-epoch bound CSV (docs/bound.md, v1)");
  command->add_option("--epoch-interval", options->bound.epoch_interval_s,
                      "Output epoch interval [s] (default 0.1)");
  command
      ->add_option("--window", options->window,
                   "Summary over START END [s] only (e.g. 7 68: S's in-tunnel segment)")
      ->expected(2);
  command->add_option("--start-position-sigma", options->bound.start_position_sigma_m,
                      "Prior 1-sigma per horizontal axis [m] (default 3)");
  command->add_option("--image-gradient-baseline", options->bound.image_gradient_baseline_m,
                      "Tunnel (image) channel: gradient baseline [m]; 0 = one wavelength "
                      "(default), 0.001 = exact coherent-sum gradient");
  command
      ->add_option("--without", options->without,
                   "Leave sensors out (ablation): rfid, imu, wheel, compass, gnss (repeatable)")
      ->check(CLI::IsMember({"rfid", "imu", "wheel", "compass", "gnss"}));
  command->add_flag("--expected", options->expected,
                    "Scenario only: bound from the expected decoded readings (no noise drawn; "
                    "fast, for planning) instead of one simulated drive");
  command->add_flag("--json", options->json, "Print the summary as JSON");
  command->add_flag("-q,--quiet", options->quiet, "No progress output on stderr");
  command->callback([options, &global] { run_bound(*options, global); });
}

}  // namespace tagnav::cli
