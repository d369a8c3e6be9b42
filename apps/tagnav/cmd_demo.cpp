// tagnav demo: the main job on the built-in default scenario (scenarios/default.yaml, embedded
// at build time with the other presets, repro/presets.hpp): simulate a drive, survey the site
// (repro/site_survey.hpp) and fit a ranging model to it, run every method with that model,
// evaluate each against the ground truth, write DIR/dataset, DIR/survey/,
// DIR/estimates/<method>.csv and DIR/report.html, and print a summary table.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "commands.hpp"
#include "progress.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/ranging/calibration.hpp"
#include "tagnav/report/html_report.hpp"
#include "tagnav/report/method_result.hpp"
#include "tagnav/repro/benchmark.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/repro/site_survey.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::cli {
namespace {

struct DemoOptions {
  std::string output = "demo";
  std::string scenario;  // empty: the built-in default
  std::optional<std::uint64_t> seed;
  bool survey = true;
  bool json = false;
};

std::string cell(double value, const char* format) {
  if (!std::isfinite(value)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// Each method is calibrated as its own paper calibrates it, by the benchmark's rule
// (repro::protocol_uses_survey): the survey is S §6.1's step, so the Song methods
// (multilateration, rfid-ekf, fusion-ekf, fukf, dr, ukf) range with its LS-SVM, take its usable
// reach as their range limit and its σ(d) as R (their common `ranging:` options,
// docs/methods/fusion-ekf.md); togashi keeps T eq. (1) with the tags' pre-measured RSSI at 1 m
// (T's calibration) on dBm data and takes the surveyed model on S's 0-255 scale (eq. (1) is a
// dBm law). The configs are the benchmark protocol's (repro::protocol_method_config), so
// `tagnav benchmark` and the demo run every method alike.
void run_demo(const DemoOptions& options, const GlobalOptions& global) {
  namespace fs = std::filesystem;
  const sim::Scenario scenario =
      options.scenario.empty() ? sim::parse_scenario(std::string(repro::preset_yaml("default")),
                                                     "<built-in default scenario>")
                               : sim::load_scenario(options.scenario);
  const std::uint64_t seed = options.seed.value_or(scenario.seed);

  io::Dataset dataset;
  {
    Progress progress(global.quiet, "demo: simulate");
    dataset = sim::simulate(scenario, seed, [&](std::string_view stage, double fraction) {
      progress.update(fraction, std::string(stage));
    });
  }
  fs::create_directories(fs::path(options.output) / "estimates");
  fs::create_directories(fs::path(options.output) / "configs");
  io::write_dataset(dataset, (fs::path(options.output) / "dataset").string());
  const double duration = dataset.groundtruth.empty()
                              ? 0.0
                              : dataset.groundtruth.back().t - dataset.groundtruth.front().t;

  // The site survey: what a user does on a real site before `tagnav calibrate` and
  // `tagnav locate --ranging`. Without it each method falls back to its built-in default
  // ranging (T eq. (1) for togashi, a generic log-distance law for the Song methods).
  std::optional<repro::SiteSurvey> survey;
  if (options.survey) {
    Progress progress(global.quiet, "demo: site survey");
    // tight's own RSSI law is fitted to the same survey (docs/methods/tight.md "Fitting the
    // image law"), as `tagnav benchmark` does: one protocol for both.
    repro::SiteSurveyOptions survey_options;
    survey_options.tight_law = true;
    survey = repro::survey_site(scenario, seed, survey_options);
    const fs::path dir = fs::path(options.output) / "survey";
    fs::create_directories(dir);
    std::ofstream samples(dir / "samples.csv", std::ios::binary | std::ios::trunc);
    samples << "# " << survey->samples.source << '\n';
    ranging::write_samples_csv(samples, survey->samples.samples);
    std::ofstream model(dir / "ranging.model", std::ios::binary | std::ios::trunc);
    survey->model->save(model);
    if (!samples || !model) throw Error(dir.string(), 0, "", "cannot write the site survey");
  }
  const estimators::DatasetContext surveyed(dataset, survey ? survey->model.get() : nullptr);
  const std::string togashi_ranging = repro::protocol_uses_survey("togashi", dataset.meta.rssi_unit)
                                          ? std::string(" and togashi (T eq. (1) needs dBm)")
                                          : std::string(", T eq. (1) for togashi");
  const estimators::DatasetContext unsurveyed(dataset, nullptr);
  report::ReportInput report;
  report.title = "tagnav demo";
  report.subtitle =
      "Built-in default scenario '" + scenario.name + "' (" + scenario.description + "), seed " +
      std::to_string(seed) + "; " + std::to_string(dataset.tags.size()) + " tags, " +
      std::to_string(dataset.rfid.size()) + " RFID receptions, " + cell(duration, "%.1f") +
      " s. Defaults for every method, plus the survey's range limit and σ(d) for the Song "
      "methods and tight's RSSI law fitted to the survey (configs/); ranging: " +
      (survey ? survey->description + " for the Song methods" + togashi_ranging
              : std::string("each method's built-in default (--no-survey)")) +
      ".";
  report.dataset = &dataset;
  nlohmann::json json_rows = nlohmann::json::array();
  std::vector<std::string> no_estimate;  // "method: why" of each method without an estimate

  const auto methods = estimators::method_names();
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const std::string& method = methods[i];
    estimators::RunResult run;
    {
      Progress progress(global.quiet, "demo: " + method + " (" + std::to_string(i + 1) + "/" +
                                          std::to_string(methods.size()) + ")");
      const YAML::Node config = repro::protocol_method_config(method, survey ? &*survey : nullptr);
      const bool ranged = survey && repro::protocol_uses_survey(method, dataset.meta.rssi_unit);
      const estimators::DatasetContext& context = ranged ? surveyed : unsurveyed;
      run = estimators::run_method(method, config, dataset, context,
                                   [&](double fraction) { progress.update(fraction); });
      // What `tagnav locate DIR/dataset --method M --config DIR/configs/M.yaml --ranging
      // DIR/survey/ranging.model` needs to give the same estimates.
      std::ofstream file(fs::path(options.output) / "configs" / (method + ".yaml"),
                         std::ios::binary | std::ios::trunc);
      file << "# tagnav demo: configuration of " << method
           << (ranged ? ", run with --ranging survey/ranging.model" : ", run without --ranging")
           << "\n"
           << (config.size() == 0 ? std::string("{}") : YAML::Dump(config)) << '\n';
      if (!file) throw Error(options.output + "/configs", 0, method, "cannot write the config");
    }
    eval::write_estimates_file(
        (fs::path(options.output) / "estimates" / (method + ".csv")).string(), run.estimates);
    const eval::Metrics metrics =
        eval::evaluate(run.estimates, dataset.groundtruth, surveyed.road());
    report.methods.push_back(report::make_method_result(run, metrics, duration));
    const std::string why = estimators::no_estimate_reason(run);
    if (!why.empty()) no_estimate.push_back(method + ": " + why);
    json_rows.push_back({{"no_estimate_reason", why},
                         {"method", method},
                         {"estimates", run.estimates.size()},
                         {"rms_m", metrics.horizontal.rms},
                         {"p95_m", metrics.horizontal.p95},
                         {"lane_rate", metrics.lane_rate},
                         {"availability", metrics.fix_availability},
                         {"run_time_s", run.wall_time_s}});
  }
  const std::string report_path = (fs::path(options.output) / "report.html").string();
  report::write_html_report_file(report, report_path);

  if (options.json) {
    nlohmann::json ranging_json = nullptr;
    if (survey) {
      ranging_json = {{"model", (fs::path(options.output) / "survey" / "ranging.model").string()},
                      {"description", survey->description},
                      {"distance_rms_m", survey->statistics.distance_error.rms}};
    }
    std::cout << nlohmann::json{{"output", options.output},
                                {"seed", seed},
                                {"ranging", ranging_json},
                                {"methods", json_rows}}
                     .dump(2)
              << '\n';
    return;
  }
  if (survey) {
    std::printf("ranging: %s for the Song methods%s\n", survey->description.c_str(),
                togashi_ranging.c_str());
    if (survey->tight_law) {
      const auto& law = *survey->tight_law;
      std::printf("tight: %s law fitted to the survey's %zu readings (%s)\n",
                  law.image_chosen ? "image" : "log-distance", law.pairs, law.reason.c_str());
    }
    std::printf("\n");
  }
  std::printf("%-16s %9s %9s %9s %9s %9s %12s\n", "method", "RMS [m]", "p95 [m]", "lane rate",
              "avail.", "rate [Hz]", "run [ms]");
  for (const auto& method : report.methods) {
    auto value = [&](const std::string& label) {
      for (const auto& [name, v] : method.summary) {
        if (name == label) return v;
      }
      return std::nan("");
    };
    std::printf(
        "%-16s %9s %9s %9s %9s %9s %12s\n", method.name.c_str(),
        cell(value("RMS [m]"), "%.3f").c_str(), cell(value("p95 [m]"), "%.3f").c_str(),
        cell(value("lane rate"), "%.3f").c_str(), cell(value("availability"), "%.3f").c_str(),
        cell(value("rate [Hz]"), "%.2f").c_str(), cell(value("run time [ms]"), "%.1f").c_str());
  }
  if (!no_estimate.empty()) std::printf("\nno estimate (docs/methods/<method>.md: its inputs):\n");
  for (const std::string& line : no_estimate) std::printf("  %s\n", line.c_str());
  std::printf("\nwrote %s/dataset,%s %s/configs/*.yaml, %s/estimates/*.csv and %s\n",
              options.output.c_str(),
              survey ? (" " + options.output + "/survey/{samples.csv,ranging.model},").c_str() : "",
              options.output.c_str(), options.output.c_str(), report_path.c_str());
}

}  // namespace

void add_demo_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* command = app.add_subcommand(
      "demo",
      "The main job, no arguments needed: simulate the built-in default scenario (a two-lane "
      "tunnel with tags and a drive with lane changes), survey the site and fit a ranging "
      "model (S §6.1's protocol in the scenario's channel, out to 30 m), run every method, "
      "evaluate, write DIR/report.html and print a summary table.");
  command->add_option("-o,--output", options->output, "Output directory")->capture_default_str();
  command->add_option("--scenario", options->scenario,
                      "Use this scenario file instead of the built-in default (docs/scenarios.md)");
  command->add_option("--seed", options->seed, "Random seed (default: the scenario's own)");
  command->add_flag(
      "!--no-survey", options->survey,
      "Skip the simulated site survey: each method then ranges with its built-in default "
      "(T eq. (1) for togashi, a generic log-distance law for the Song methods) instead of a "
      "model fitted to the scenario's channel (written to DIR/survey/ranging.model)");
  command->add_flag("--json", options->json, "Print the summary as JSON");
  command->callback([options, &global] { run_demo(*options, global); });
}

}  // namespace tagnav::cli
