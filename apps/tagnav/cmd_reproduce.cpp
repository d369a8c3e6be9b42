// tagnav reproduce togashi|song: runs a paper's experiments (SPEC §5.2) on simulated drives
// over several seeds and writes tables and figures with the published values beside ours
// (DIR/README.md, DIR/tables/, DIR/figures/ as CSV and SVG, DIR/report.html).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "run_settings.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::cli {
namespace {

struct ReproduceCliOptions {
  std::string paper;
  std::string output;  // empty: reproduce/<paper>
  std::vector<std::uint64_t> seeds;
  unsigned seed_count = 5;
  unsigned threads = 0;  // 0: hardware concurrency
  std::vector<std::string> only;
  bool list = false;
  bool json = false;
};

std::vector<repro::ExperimentInfo> experiments_of(const std::string& paper) {
  return paper == "togashi" ? repro::togashi_experiments() : repro::song_experiments();
}

nlohmann::json table_json(const report::Table& table) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : table.rows) {
    nlohmann::json cells = nlohmann::json::array();
    for (const auto& cell : row) {
      if (const auto* text = std::get_if<std::string>(&cell)) {
        cells.push_back(*text);
      } else {
        const double value = std::get<double>(cell);
        cells.push_back(std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr));
      }
    }
    rows.push_back(std::move(cells));
  }
  return {{"id", table.id}, {"title", table.title}, {"columns", table.columns}, {"rows", rows}};
}

void run_reproduce(const ReproduceCliOptions& cli, const GlobalOptions& global) {
  namespace fs = std::filesystem;
  if (cli.list) {
    for (const auto& info : experiments_of(cli.paper))
      std::cout << info.id << "\t" << info.description << "\n";
    return;
  }
  repro::ReproOptions options;
  options.seeds = seeds_to_run(cli.seeds, cli.seed_count);
  options.threads = threads_to_use(cli.threads);
  options.only = cli.only;
  options.validate();

  Progress progress(global.quiet || cli.json, "reproduce " + cli.paper + ":");
  options.progress = [&](std::string_view experiment, double fraction) {
    progress.update(fraction, std::string(experiment));
  };
  const auto start = std::chrono::steady_clock::now();
  const report::ExperimentReport result =
      cli.paper == "togashi" ? repro::reproduce_togashi(options) : repro::reproduce_song(options);
  const double run_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.done();

  const fs::path dir =
      cli.output.empty() ? fs::path("reproduce") / cli.paper : fs::path(cli.output);
  const report::ExperimentOutputs written = report::write_experiment_outputs(result, dir);

  if (cli.json) {
    nlohmann::json out{{"paper", cli.paper},         {"seeds", options.seeds},
                       {"threads", options.threads}, {"wall_time_s", run_s},
                       {"output", dir.string()},     {"svg_written", written.svg_written},
                       {"messages", result.messages}};
    out["tables"] = nlohmann::json::array();
    for (const auto& table : result.tables) out["tables"].push_back(table_json(table));
    out["figures"] = nlohmann::json::array();
    for (const auto& figure : result.figures) out["figures"].push_back(figure.id);
    std::cout << out.dump(2) << "\n";
    return;
  }
  for (const auto& table : result.tables) {
    report::write_table_markdown(table, std::cout);
    std::cout << "\n";
  }
  for (const auto& message : result.messages) std::cout << "note: " << message << "\n";
  std::cout << "reproduce " << cli.paper << ": " << result.tables.size() << " tables, "
            << result.figures.size() << " figures over " << options.seeds.size() << " seeds in "
            << run_s << " s (" << options.threads << " threads); wrote " << written.files.size()
            << " files to " << dir.string() << "/ (README.md, report.html"
            << (written.svg_written ? ", figures/*.svg" : "; no SVG: gnuplot not found") << ")\n";
}

}  // namespace

void add_reproduce_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<ReproduceCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce",
      "Run a paper's experiments on simulated drives over several seeds and write tables and\n"
      "figures with the published values beside ours: DIR/README.md (all tables), DIR/tables/\n"
      "(Markdown + CSV), DIR/figures/ (CSV + SVG via gnuplot), DIR/report.html (interactive).\n"
      "togashi: T Figs. 5-10 and Table V. song: S Tables 1-4 and Fig. 16. See\n"
      "docs/reproduction/<paper>.md for the calibration and the comparison.");
  cmd->add_option("paper", options->paper, "Paper: togashi or song")
      ->required()
      ->check(CLI::IsMember({"togashi", "song"}));
  cmd->add_option("-o,--output", options->output, "Output directory (default reproduce/PAPER)");
  cmd->add_option("--seeds", options->seeds, "Explicit simulation seeds (default 1..N)")
      ->delimiter(',');
  cmd->add_option("-n,--seed-count", options->seed_count,
                  "Number of seeds 1..N when --seeds is not given")
      ->check(CLI::Range(1U, 1000U))
      ->default_val(5);
  cmd->add_option("-j,--threads", options->threads, "Worker threads (default: all cores)");
  cmd->add_option("--only", options->only, "Run only these experiments (ids from --list)")
      ->delimiter(',');
  cmd->add_flag("--list", options->list, "List the paper's experiments and exit");
  cmd->add_flag("--json", options->json, "Print the tables as JSON instead of Markdown");
  cmd->callback([options, &global] { run_reproduce(*options, global); });
}

}  // namespace tagnav::cli
