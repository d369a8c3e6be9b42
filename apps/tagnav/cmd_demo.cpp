// tagnav demo: the main job on the built-in default scenario (scenarios/default.yaml, embedded
// at build time with the other presets, repro/presets.hpp): simulate a drive, run every method,
// evaluate each against the ground truth, write DIR/dataset, DIR/estimates/<method>.csv and
// DIR/report.html, and print a summary table.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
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
#include "tagnav/report/html_report.hpp"
#include "tagnav/report/method_result.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::cli {
namespace {

struct DemoOptions {
  std::string output = "demo";
  std::string scenario;  // empty: the built-in default
  std::optional<std::uint64_t> seed;
  bool json = false;
};

std::string cell(double value, const char* format) {
  if (!std::isfinite(value)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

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
  io::write_dataset(dataset, (fs::path(options.output) / "dataset").string());
  const double duration = dataset.groundtruth.empty()
                              ? 0.0
                              : dataset.groundtruth.back().t - dataset.groundtruth.front().t;

  const estimators::DatasetContext context(dataset, nullptr);
  report::ReportInput report;
  report.title = "tagnav demo";
  report.subtitle = "Built-in default scenario '" + scenario.name + "' (" + scenario.description +
                    "), seed " + std::to_string(seed) + "; " + std::to_string(dataset.tags.size()) +
                    " tags, " + std::to_string(dataset.rfid.size()) + " RFID receptions, " +
                    cell(duration, "%.1f") + " s. Every method with its default configuration.";
  report.dataset = &dataset;
  nlohmann::json json_rows = nlohmann::json::array();

  const auto methods = estimators::method_names();
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const std::string& method = methods[i];
    estimators::RunResult run;
    {
      Progress progress(global.quiet, "demo: " + method + " (" + std::to_string(i + 1) + "/" +
                                          std::to_string(methods.size()) + ")");
      run = estimators::run_method(method, YAML::Node(YAML::NodeType::Map), dataset, context,
                                   [&](double fraction) { progress.update(fraction); });
    }
    eval::write_estimates_file(
        (fs::path(options.output) / "estimates" / (method + ".csv")).string(), run.estimates);
    const eval::Metrics metrics =
        eval::evaluate(run.estimates, dataset.groundtruth, context.road());
    report.methods.push_back(report::make_method_result(run, metrics, duration));
    json_rows.push_back({{"method", method},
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
    std::cout << nlohmann::json{{"output", options.output}, {"seed", seed}, {"methods", json_rows}}
                     .dump(2)
              << '\n';
    return;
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
  std::printf("\nwrote %s/dataset, %s/estimates/*.csv and %s\n", options.output.c_str(),
              options.output.c_str(), report_path.c_str());
}

}  // namespace

void add_demo_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* command = app.add_subcommand(
      "demo",
      "The main job, no arguments needed: simulate the built-in default scenario (a two-lane "
      "tunnel with tags and a drive with lane changes), run every method, evaluate, write "
      "DIR/report.html and print a summary table.");
  command->add_option("-o,--output", options->output, "Output directory")->capture_default_str();
  command->add_option("--scenario", options->scenario,
                      "Use this scenario file instead of the built-in default (docs/scenarios.md)");
  command->add_option("--seed", options->seed, "Random seed (default: the scenario's own)");
  command->add_flag("--json", options->json, "Print the summary as JSON");
  command->callback([options, &global] { run_demo(*options, global); });
}

}  // namespace tagnav::cli
