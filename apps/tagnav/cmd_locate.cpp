// tagnav locate DIR --method NAME -o estimates.csv: runs one estimator over a dataset
// (recorded or simulated). With --follow, events come from standard input one per line
// (io/event_line.hpp) and estimates are written as they come (on-car use); DIR then supplies
// only dataset.yaml and tags.csv.

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "progress.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/event_line.hpp"
#include "tagnav/io/event_stream.hpp"
#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::cli {
namespace {

struct LocateOptions {
  std::string dataset;
  std::string method;
  std::string config;
  std::string ranging;
  std::string output;
  bool follow = false;
  bool json = false;
};

YAML::Node load_config(const std::string& path) {
  if (path.empty()) return YAML::Node(YAML::NodeType::Map);
  try {
    YAML::Node node = YAML::LoadFile(path);
    if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
    if (!node.IsMap())
      throw Error(path, 1, "", "a method configuration must be a YAML map of options");
    return node;
  } catch (const YAML::BadFile&) {
    throw Error(path, 0, "--config", "cannot open the file");
  } catch (const YAML::Exception& e) {
    throw Error(path, static_cast<std::size_t>(e.mark.line + 1), "", e.msg);
  }
}

// One estimates.csv row (the writer's format, without its header line).
std::string estimate_row(const estimators::Estimate& estimate) {
  std::ostringstream text;
  eval::write_estimates_csv(text, {estimate});
  std::string row = text.str();
  row.erase(0, row.find('\n') + 1);
  return row;
}

void print_summary(const estimators::RunResult& run, double duration_s, bool json,
                   std::ostream& out) {
  const auto& summary = run.summary;
  if (json) {
    nlohmann::json doc = {{"method", run.method},
                          {"events_total", run.events_total},
                          {"events_used", summary.events_used},
                          {"ignored", summary.ignored},
                          {"rejected", summary.rejected},
                          {"estimates", run.estimates.size()},
                          {"epochs_without_fix", summary.epochs_without_fix},
                          {"wall_time_s", run.wall_time_s},
                          {"drive_duration_s", duration_s}};
    out << doc.dump(2) << '\n';
    return;
  }
  out << run.method << ": " << run.estimates.size() << " estimates, " << summary.epochs_without_fix
      << " epochs without fix; " << run.events_total << " events (" << summary.events_used
      << " used";
  // Ignored: valid input the method does not use (docs/methods); rejected: bad input.
  for (const auto& [reason, count] : summary.ignored)
    out << ", " << count << " ignored: " << reason;
  for (const auto& [reason, count] : summary.rejected)
    out << ", " << count << " rejected: " << reason;
  out << "); " << std::fixed << std::setprecision(3) << run.wall_time_s * 1e3 << " ms";
  if (run.wall_time_s > 0 && duration_s > 0) {
    out << " (" << std::setprecision(0) << duration_s / run.wall_time_s << "x real time)";
  }
  out << '\n';
}

void run_batch(const LocateOptions& options, const GlobalOptions& global) {
  const io::Dataset dataset = io::read_dataset(options.dataset);
  const std::unique_ptr<ranging::RangingModel> model =
      options.ranging.empty() ? nullptr : ranging::load_ranging_model_file(options.ranging);
  const estimators::DatasetContext context(dataset, model.get());
  Progress progress(global.quiet, "locate " + options.method);
  const auto run =
      estimators::run_method(options.method, load_config(options.config), dataset, context,
                             [&](double fraction) { progress.update(fraction); });
  progress.done();
  eval::write_estimates_file(options.output, run.estimates);
  double duration = 0.0;
  const io::EventStream stream(dataset);
  if (stream.size() > 0) {
    double first = 0.0, last = 0.0;
    bool any = false;
    for (const io::EventRef event : stream) {
      if (!any) first = event.t();
      last = event.t();
      any = true;
    }
    duration = last - first;
  }
  print_summary(run, duration, options.json, options.json ? std::cout : std::cerr);
}

// Streaming: one event per line on stdin, one estimate row per epoch on the output as soon as
// it exists. Bad lines are reported with their line number and counted, never fatal.
void run_follow(const LocateOptions& options) {
  const io::Dataset dataset = io::read_dataset(options.dataset);
  const std::unique_ptr<ranging::RangingModel> model =
      options.ranging.empty() ? nullptr : ranging::load_ranging_model_file(options.ranging);
  const estimators::DatasetContext context(dataset, model.get());
  const auto estimator =
      estimators::make_estimator(options.method, context.context(), load_config(options.config));

  std::ofstream file;
  std::ostream* out = &std::cout;
  if (options.output != "-") {
    file.open(options.output);
    if (!file) throw Error(options.output, 0, "-o", "cannot open for writing");
    out = &file;
  }
  *out << eval::estimates_csv_header() << '\n' << std::flush;

  estimators::RunResult run;
  run.method = estimator->name();
  std::vector<estimators::Estimate> fresh;
  std::string line;
  std::size_t line_number = 0, bad_lines = 0, out_of_order = 0;
  double last_t = -std::numeric_limits<double>::infinity(), first_t = 0.0;
  const auto start = std::chrono::steady_clock::now();
  auto emit = [&] {
    if (context.road() != nullptr)
      estimators::apply_lane_recognition(*context.road(), fresh, {}, false);
    for (const auto& estimate : fresh) *out << estimate_row(estimate);
    if (!fresh.empty()) out->flush();
    run.estimates.insert(run.estimates.end(), fresh.begin(), fresh.end());
    fresh.clear();
  };
  while (std::getline(std::cin, line)) {
    ++line_number;
    const auto parsed = io::parse_event_line(line);
    if (!parsed.error.empty()) {
      ++bad_lines;
      std::cerr << "tagnav: <stdin>:" << line_number << ": " << parsed.error << " (line skipped)\n";
      continue;
    }
    if (!parsed.event) continue;
    const double t = io::event_time(*parsed.event);
    if (t < last_t) {
      ++out_of_order;
      std::cerr << "tagnav: <stdin>:" << line_number << ": t = " << t << " goes back in time (last "
                << last_t << "); event skipped\n";
      continue;
    }
    if (run.events_total == 0) first_t = t;
    last_t = t;
    ++run.events_total;
    estimator->process(*parsed.event, fresh);
    emit();
  }
  estimator->finish(fresh);
  emit();
  run.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.summary = estimator->summary();
  // Refused before reaching the estimator: rejected, and part of the input total so that
  // used + ignored + rejected = events_total still holds.
  if (bad_lines > 0) run.summary.rejected["malformed line"] += bad_lines;
  if (out_of_order > 0) run.summary.rejected["timestamp goes back in time"] += out_of_order;
  run.events_total += bad_lines + out_of_order;
  print_summary(run, run.events_total > 0 ? last_t - first_t : 0.0, options.json, std::cerr);
}

}  // namespace

void add_locate_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<LocateOptions>();
  std::string methods;
  for (const auto& name : estimators::method_names())
    methods += (methods.empty() ? "" : ", ") + name;
  CLI::App* command = app.add_subcommand(
      "locate",
      "Run one positioning method on a dataset and write its estimates (estimates.csv, "
      "docs/dataset-format.md). Methods: " +
          methods + ".");
  command->add_option("DIR", options->dataset, "Dataset directory")->required();
  command->add_option("-m,--method", options->method, "Method name: " + methods)->required();
  command->add_option(
      "-c,--config", options->config,
      "YAML map of the method's options (docs/methods/<method>.md); defaults otherwise");
  command->add_option("--ranging", options->ranging,
                      "Ranging model file from `tagnav calibrate` (RSSI -> distance); "
                      "default: the method's own model");
  command
      ->add_option("-o,--output", options->output,
                   "Estimates CSV to write ('-' = stdout with --follow)")
      ->required();
  command->add_flag(
      "--follow", options->follow,
      "Read events from stdin, one per line (imu,t,ax,ay,az,gx,gy,gz | wheel,t,speed | "
      "compass,t,yaw | rfid,t,antenna,tag_id,rssi) and write estimates as they come; "
      "DIR supplies dataset.yaml and tags.csv");
  command->add_flag("--json", options->json, "Print the run summary as JSON on stdout");
  command->callback([options, &global] {
    if (options->follow) {
      run_follow(*options);
    } else {
      run_batch(*options, global);
    }
  });
}

}  // namespace tagnav::cli
