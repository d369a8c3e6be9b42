// tagnav plan ROAD.yaml: the cheapest tag layout for lane-level positioning on a road
// (repro/plan.hpp): the bound of every candidate, T §VI's cost, the Pareto front, the methods
// simulated on the front; DIR/README.md, DIR/plan.csv, DIR/plan.html.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "run_settings.hpp"
#include "tagnav/repro/plan.hpp"

namespace tagnav::cli {
namespace {

struct PlanCliOptions {
  std::string file;
  std::string output = "plan";
  double target = 0.5;
  unsigned threads = 0;
  std::size_t max_simulated = 12;
  std::vector<std::string> methods;
  bool json = false;
};

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json row_json(const repro::PlanRow& r) {
  return {{"spacing_m", r.candidate.spacing_m},
          {"layout", repro::to_string(r.candidate.layout)},
          {"antennas", r.candidate.antennas},
          {"tx_interval_s", r.candidate.tx_interval_s},
          {"tag_power_db", r.candidate.tag_power_db},
          {"tags_per_km", number(r.cost.tags_per_km)},
          {"install_usd_per_km", number(r.cost.install_usd_per_km)},
          {"maintenance_usd_per_km_year", number(r.cost.maintenance_usd_per_km_year)},
          {"total_usd_per_km", number(r.cost.total_usd_per_km)},
          {"bound_cross_m", number(r.bound_cross_m)},
          {"bound_lateral_p95_m", number(r.bound_lateral_p95_m)},
          {"pareto", r.pareto},
          {"simulated", r.simulated},
          {"best_method", r.best_method},
          {"best_rms_m", r.simulated ? number(r.best_rms_m) : nlohmann::json()},
          {"best_lateral_p95_m", r.simulated ? number(r.best_lateral_p95_m) : nlohmann::json()},
          {"best_lane_rate", r.simulated ? number(r.best_lane_rate) : nlohmann::json()}};
}

void run_plan_command(const PlanCliOptions& cli, const GlobalOptions& global) {
  const repro::PlanSpec spec = repro::load_plan(cli.file);
  repro::PlanOptions options;
  options.target_lateral_p95_m = cli.target;
  options.threads = threads_to_use(cli.threads);
  options.max_simulated = cli.max_simulated;
  options.methods = cli.methods;
  options.validate();
  Progress progress(global.quiet || cli.json, "plan:");
  options.progress = [&](std::string_view stage, double fraction) {
    progress.update(fraction, std::string(stage));
  };
  const repro::PlanResult result = repro::run_plan(spec, options);
  progress.done();
  repro::write_plan_outputs(result, std::filesystem::path(cli.output));

  auto pick = [&](long i) {
    return i < 0 ? nlohmann::json() : row_json(result.rows[static_cast<std::size_t>(i)]);
  };
  if (cli.json) {
    nlohmann::json front = nlohmann::json::array();
    for (const auto& row : result.rows) {
      if (row.pareto) front.push_back(row_json(row));
    }
    std::cout << nlohmann::json{{"plan", cli.file},
                                {"candidates", result.rows.size()},
                                {"target_lateral_p95_m", cli.target},
                                {"cheapest_by_bound", pick(result.cheapest_by_bound)},
                                {"cheapest_by_simulation", pick(result.cheapest_by_simulation)},
                                {"front", front},
                                {"wall_time_s", result.wall_time_s},
                                {"output", cli.output}}
                     .dump(2)
              << "\n";
    return;
  }
  auto line = [&](const char* label, long i) {
    std::cout << label;
    if (i < 0) {
      std::cout << "none reaches the target\n";
      return;
    }
    const auto& r = result.rows[static_cast<std::size_t>(i)];
    std::cout << repro::to_string(r.candidate.layout) << " every " << r.candidate.spacing_m
              << " m, " << r.candidate.antennas << " antennas, T_tx " << r.candidate.tx_interval_s
              << " s: " << r.cost.tags_per_km << " tags/km, " << r.cost.total_usd_per_km
              << " $/km, bound lateral p95 " << r.bound_lateral_p95_m << " m";
    if (r.simulated)
      std::cout << ", " << r.best_method << " lateral p95 " << r.best_lateral_p95_m << " m";
    std::cout << "\n";
  };
  std::cout << "plan " << cli.file << ": " << result.rows.size() << " candidates in "
            << result.wall_time_s << " s; target cross-track 95 % <= " << cli.target << " m\n";
  line("cheapest by the bound:      ", result.cheapest_by_bound);
  line("cheapest by simulation:     ", result.cheapest_by_simulation);
  std::cout << "wrote " << cli.output << "/README.md, " << cli.output << "/plan.csv and "
            << cli.output << "/plan.html\n";
}

}  // namespace

void add_plan_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<PlanCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "plan",
      "Which tag layout gives lane-level positioning on a road, at what cost: sweep tag\n"
      "spacing, layout, antennas per car and transmit interval; the posterior Cramer-Rao\n"
      "bound of each (fast), T §VI's cost per km, the Pareto front of cross-track 95 % against\n"
      "cost, the methods simulated on the front, the cheapest layout reaching the target.\n"
      "Writes DIR/README.md, DIR/plan.csv, DIR/plan.html. See docs/planning.md.");
  cmd->add_option("plan", options->file, "Plan file (YAML, docs/planning.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", options->output, "Output directory")->capture_default_str();
  cmd->add_option("--target-lateral-p95", options->target,
                  "Lane-level target: cross-track 95 % [m]")
      ->capture_default_str();
  cmd->add_option("-j,--threads", options->threads, "Worker threads (default: all cores)");
  cmd->add_option("--max-simulated", options->max_simulated,
                  "Front candidates simulated with the methods (0 = bound only)")
      ->capture_default_str();
  cmd->add_option("--methods", options->methods, "Methods simulated on the front (default: all)")
      ->delimiter(',');
  cmd->add_flag("--json", options->json, "Print the answer and the front as JSON");
  cmd->callback([options, &global] { run_plan_command(*options, global); });
}

}  // namespace tagnav::cli
