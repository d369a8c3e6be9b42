// tagnav report DIR --estimates A.csv [B.csv ...] -o report.html: one self-contained HTML
// report (docs/report.md) comparing any number of estimate files against a dataset.

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/efficiency.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/report/html_report.hpp"
#include "tagnav/report/method_result.hpp"

namespace tagnav::cli {
namespace {

struct ReportOptions {
  std::string dataset;
  std::vector<std::string> estimates;
  std::vector<std::string> names;
  std::string output = "report.html";
  std::string title;
  bool exclude_ends = false;
  std::string bound_csv;  // --bound; empty = computed from the dataset when possible
  bool no_bound = false;
};

void run_report(const ReportOptions& options) {
  if (!options.names.empty() && options.names.size() != options.estimates.size()) {
    throw Error("", 0, "--name",
                "give one --name per --estimates file (" +
                    std::to_string(options.estimates.size()) + " files, " +
                    std::to_string(options.names.size()) + " names)");
  }
  const io::Dataset dataset = io::read_dataset(options.dataset);
  const estimators::DatasetContext context(dataset, nullptr);
  report::ReportInput input;
  input.title = options.title.empty() ? "tagnav report: " + options.dataset : options.title;
  input.subtitle = "Dataset " + options.dataset + "; " + std::to_string(options.estimates.size()) +
                   " estimate file(s).";
  input.dataset = &dataset;
  const double duration = dataset.groundtruth.size() > 1
                              ? dataset.groundtruth.back().t - dataset.groundtruth.front().t
                              : 0.0;
  eval::MetricsOptions metrics_options;
  metrics_options.exclude_ends = options.exclude_ends;
  // The PCRB of the drive (docs/bound.md): drawn beside the error curves, and RMS / bound in
  // the summary table.
  std::optional<bound::BoundResult> bound;
  if (!options.no_bound) {
    if (!options.bound_csv.empty()) {
      bound = bound::read_bound_csv(options.bound_csv);
      input.bound_source = "from " + std::filesystem::path(options.bound_csv).filename().string();
    } else if (dataset.groundtruth.size() >= 2 && !dataset.meta.antennas.empty() &&
               !dataset.rfid.empty()) {
      try {
        bound = bound::compute_bound(dataset, bound::channel_information(dataset), {});
        input.bound_source = "dataset defaults";
      } catch (const Error& e) {
        input.messages.push_back(std::string("bound not computed: ") + e.what());
      }
    }
    if (bound) input.bound = &*bound;
  }
  for (std::size_t i = 0; i < options.estimates.size(); ++i) {
    const std::string& path = options.estimates[i];
    estimators::RunResult run;
    run.method =
        options.names.empty() ? std::filesystem::path(path).stem().string() : options.names[i];
    run.estimates = eval::read_estimates_file(path);
    run.wall_time_s = std::nan("");  // not known from a file
    const eval::Metrics metrics =
        eval::evaluate(run.estimates, dataset.groundtruth, context.road(), metrics_options);
    auto result = report::make_method_result(run, metrics, duration);
    if (bound) {
      const eval::Efficiency e = eval::efficiency(metrics, *bound);
      const double nan = std::nan("");
      result.summary.emplace_back("bound RMS [m]", e.valid() ? e.bound_horizontal_m : nan);
      result.summary.emplace_back("RMS / bound", e.valid() ? e.ratio_horizontal : nan);
      result.summary.emplace_back("lateral RMS / bound",
                                  e.valid() && e.cross_epochs > 0 ? e.ratio_cross : nan);
    }
    if (!run.estimates.empty() && metrics.epochs_scored == 0 && !dataset.groundtruth.empty()) {
      const std::string warning = path +
                                  ": no estimate falls within the ground truth's time span (" +
                                  std::to_string(dataset.groundtruth.front().t) + " .. " +
                                  std::to_string(dataset.groundtruth.back().t) +
                                  " s): are these estimates of another dataset?";
      std::cerr << "tagnav: warning: " << warning << '\n';
      input.messages.push_back(warning);
    }
    if (run.estimates.empty())
      std::cerr << "tagnav: warning: " << path << ": no estimates (no fix at all)\n";
    input.methods.push_back(std::move(result));
  }
  report::write_html_report_file(input, options.output);
  std::cout << "wrote " << options.output << " (" << input.methods.size() << " method(s))\n";
}

}  // namespace

void add_report_command(CLI::App& app, GlobalOptions& /*global*/) {
  auto options = std::make_shared<ReportOptions>();
  CLI::App* command = app.add_subcommand(
      "report",
      "Write one self-contained HTML report (opens offline): map of road, lanes and tags with the "
      "ground truth and every trajectory, error over time, error CDF, lane timeline, received "
      "signals, summary table.");
  command
      ->add_option("DIR", options->dataset, "Dataset directory (with groundtruth.csv for errors)")
      ->required();
  command
      ->add_option("-e,--estimates", options->estimates, "Estimates CSV files (tagnav locate -o)")
      ->required()
      ->expected(1, -1);
  command
      ->add_option("-n,--name", options->names,
                   "Display name per estimates file (default: file stem)")
      ->expected(0, -1);
  command->add_option("-o,--output", options->output, "HTML file to write")->capture_default_str();
  command->add_option("--title", options->title, "Report title");
  command->add_flag("--exclude-ends", options->exclude_ends,
                    "Do not score the first and last estimate (T §IV)");
  command->add_option("--bound", options->bound_csv,
                      "PCRB CSV (tagnav bound -o) drawn beside the errors; default: computed from "
                      "the dataset with docs/bound.md's defaults when it has ground truth");
  command->add_flag("--no-bound", options->no_bound, "Leave the bound out of the report");
  command->callback([options] { run_report(*options); });
}

}  // namespace tagnav::cli
