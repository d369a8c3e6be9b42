// tagnav benchmark: every method on every benchmark preset over several seeds (the accuracy
// yardstick, repro/benchmark.hpp), written as DIR/README.md, DIR/benchmark.csv,
// DIR/benchmark_runs.csv and DIR/benchmark.html.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "run_settings.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/benchmark.hpp"
#include "tagnav/repro/presets.hpp"

namespace tagnav::cli {
namespace {

struct BenchmarkCliOptions {
  std::string output = "benchmark";
  std::vector<std::string> presets;  // empty: the default set; "all": every preset
  std::vector<std::string> methods;
  std::vector<std::uint64_t> seeds;
  unsigned seed_count = 3;
  unsigned threads = 0;  // 0: hardware concurrency
  bool survey = true;
  bool bound = true;
  std::vector<std::string> configs;   // METHOD=FILE
  std::vector<std::string> variants;  // LABEL=METHOD:FILE
  bool list = false;
  bool json = false;
};

// FILE's text into config.yaml (parsed and checked later, with FILE named in the errors).
void read_config_file(repro::MethodConfig& config, const char* option) {
  std::ifstream file(config.source, std::ios::binary);
  if (!file) throw Error(config.source, 0, option, "cannot open the file");
  std::ostringstream text;
  text << file.rdbuf();
  config.yaml = text.str();
}

// --config METHOD=FILE: the method's options from FILE (parsed and checked by
// BenchmarkOptions::validate and before the runs, with FILE and its line in the errors).
repro::MethodConfig read_method_config(const std::string& argument) {
  const auto equals = argument.find('=');
  if (equals == std::string::npos || equals == 0 || equals + 1 == argument.size()) {
    throw Error("", 0, "--config", "expected METHOD=FILE, got '" + argument + "'");
  }
  repro::MethodConfig config;
  config.method = argument.substr(0, equals);
  config.source = argument.substr(equals + 1);
  read_config_file(config, "--config");
  return config;
}

// --variant LABEL=METHOD:FILE: an extra column LABEL running METHOD with FILE's options.
repro::MethodConfig read_variant(const std::string& argument) {
  const auto equals = argument.find('=');
  const auto colon = argument.find(':', equals == std::string::npos ? 0 : equals);
  if (equals == std::string::npos || equals == 0 || colon == std::string::npos ||
      colon == equals + 1 || colon + 1 == argument.size()) {
    throw Error("", 0, "--variant", "expected LABEL=METHOD:FILE, got '" + argument + "'");
  }
  repro::MethodConfig config;
  config.label = argument.substr(0, equals);
  config.method = argument.substr(equals + 1, colon - equals - 1);
  config.source = argument.substr(colon + 1);
  read_config_file(config, "--variant");
  return config;
}

nlohmann::json number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json spread_json(const repro::SeedSpread& s) {
  return {{"mean", number(s.mean)}, {"min", number(s.min)}, {"max", number(s.max)},
          {"sd", number(s.sd)},     {"count", s.count},     {"missing", s.missing}};
}

nlohmann::json configs_json(const std::vector<repro::MethodConfig>& configs) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& config : configs) {
    out.push_back({{"method", config.method},
                   {"variant", config.label},
                   {"file", config.source},
                   {"yaml", config.yaml}});
  }
  return out;
}

void run_benchmark_command(const BenchmarkCliOptions& cli, const GlobalOptions& global) {
  if (cli.list) {
    const auto defaults = repro::default_benchmark_presets();
    for (const auto& name : repro::preset_names()) {
      const bool in_default = std::find(defaults.begin(), defaults.end(), name) != defaults.end();
      std::cout << name << (in_default ? "\tdefault" : "") << "\n";
    }
    return;
  }
  repro::BenchmarkOptions options;
  if (cli.presets.size() == 1 && cli.presets.front() == "all") {
    options.presets = repro::preset_names();
  } else {
    options.presets = cli.presets;
  }
  options.methods = cli.methods;
  options.seeds = seeds_to_run(cli.seeds, cli.seed_count);
  options.threads = threads_to_use(cli.threads);
  options.survey = cli.survey;
  options.bound = cli.bound;
  for (const auto& argument : cli.configs) {
    options.method_configs.push_back(read_method_config(argument));
  }
  for (const auto& argument : cli.variants) {
    options.method_configs.push_back(read_variant(argument));
  }
  options.validate();

  Progress progress(global.quiet || cli.json, "benchmark:");
  options.progress = [&](std::string_view stage, double fraction) {
    progress.update(fraction, std::string(stage));
  };
  const repro::BenchmarkResult result = repro::run_benchmark(options);
  progress.done();
  const repro::BenchmarkOutputs written =
      repro::write_benchmark_outputs(result, std::filesystem::path(cli.output));

  if (cli.json) {
    nlohmann::json cells = nlohmann::json::array();
    for (const auto& cell : result.cells) {
      cells.push_back({{"preset", cell.preset},
                       {"method", cell.method},
                       {"rms_m", spread_json(cell.rms_m)},
                       {"p95_m", spread_json(cell.p95_m)},
                       {"lateral_rms_m", spread_json(cell.lateral_rms_m)},
                       {"lane_rate", spread_json(cell.lane_rate)},
                       {"availability", spread_json(cell.availability)},
                       {"run_time_s", spread_json(cell.run_time_s)},
                       {"bound_m", spread_json(cell.bound_m)},
                       {"bound_cross_m", spread_json(cell.bound_cross_m)},
                       {"rms_over_bound", spread_json(cell.rms_over_bound)},
                       {"lateral_over_bound", spread_json(cell.lateral_over_bound)},
                       {"error", cell.error},
                       {"worst_seed", cell.worst_seed},
                       {"worst_rms_m", number(cell.worst_rms_m)},
                       {"non_finite", cell.non_finite}});
    }
    std::cout << nlohmann::json{{"presets", result.presets},
                                {"methods", result.methods},
                                {"seeds", result.seeds},
                                {"threads", result.threads},
                                {"survey", result.survey},
                                {"bound", result.bound},
                                {"configs", configs_json(result.method_configs)},
                                {"wall_time_s", result.wall_time_s},
                                {"output", cli.output},
                                {"messages", written.messages},
                                {"cells", cells}}
                     .dump(2)
              << "\n";
    return;
  }
  const report::ExperimentReport report = repro::benchmark_report(result);
  report::write_table_markdown(report.tables.front(), std::cout);
  for (const auto& message : report.messages) std::cout << "note: " << message << "\n";
  for (const auto& message : written.messages) std::cout << "note: " << message << "\n";
  std::cout << "\nbenchmark: " << result.presets.size() << " presets x " << result.methods.size()
            << " methods x " << result.seeds.size() << " seeds in " << result.wall_time_s << " s ("
            << result.threads << " threads); wrote " << cli.output << "/README.md, " << cli.output
            << "/benchmark.csv, " << cli.output << "/benchmark_runs.csv and " << cli.output
            << "/benchmark.html\n";
}

}  // namespace

void add_benchmark_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<BenchmarkCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "benchmark",
      "The accuracy yardstick: every method on every benchmark preset (paper presets, fault,\n"
      "standstill, long-tunnel and dBm-start variants) over several seeds, with the demo's\n"
      "protocol (site survey for the ranging methods, no GNSS start). Writes DIR/README.md\n"
      "(Markdown table), DIR/benchmark.csv, DIR/benchmark_runs.csv and DIR/benchmark.html:\n"
      "RMS (mean, min-max, worst seed), p95, lateral RMS, lane rate, availability, the PCRB\n"
      "(tagnav bound) and RMS/bound, run time.\n"
      "See docs/accuracy.md.");
  cmd->add_option("-o,--output", options->output, "Output directory")->capture_default_str();
  cmd->add_option("--presets", options->presets,
                  "Presets to run (names from --list; 'all' = every embedded preset; default: "
                  "the benchmark set marked by --list)")
      ->delimiter(',');
  cmd->add_option("--methods", options->methods,
                  "Methods to run (default: every method of this build)")
      ->delimiter(',');
  cmd->add_option("--seeds", options->seeds, "Explicit simulation seeds (default 1..N)")
      ->delimiter(',');
  cmd->add_option("-n,--seed-count", options->seed_count,
                  "Number of seeds 1..N when --seeds is not given")
      ->check(CLI::Range(1U, 1000U))
      ->default_val(3);
  cmd->add_option("-j,--threads", options->threads, "Worker threads (default: all cores)");
  cmd->add_option("-c,--config", options->configs,
                  "METHOD=FILE: run METHOD with the options in FILE (the YAML map `tagnav locate "
                  "--config` takes), merged over the protocol's configuration key by key (a key "
                  "in FILE wins; maps merge, so `ranging: {max_range_m: 10}` keeps the survey's "
                  "σ(d)); repeat for other methods. README.md and --json record it")
      ->type_name("METHOD=FILE");
  cmd->add_option("--variant", options->variants,
                  "LABEL=METHOD:FILE: also run METHOD with the options in FILE (merged as "
                  "--config merges them) as an extra column LABEL, on the same drives as the "
                  "methods: an option beside the default in one table; repeat for more")
      ->type_name("LABEL=METHOD:FILE");
  cmd->add_flag("!--no-survey", options->survey,
                "No site survey: every method ranges with its built-in default model");
  cmd->add_flag("!--no-bound", options->bound,
                "Skip the posterior Cramér-Rao bound of each drive (no bound, RMS/bound columns)");
  cmd->add_flag("--list", options->list,
                "List the embedded presets (the default benchmark set marked) and exit");
  cmd->add_flag("--json", options->json, "Print every cell as JSON instead of Markdown");
  cmd->callback([options, &global] { run_benchmark_command(*options, global); });
}

}  // namespace tagnav::cli
