// tagnav locate DIR --method NAME -o estimates.csv: runs one estimator over a dataset
// (recorded or simulated). With --follow, events come from standard input one per line
// (io/event_line.hpp) and estimates are written as they come (on-car use); DIR then supplies
// only dataset.yaml and tags.csv.

#include <yaml-cpp/yaml.h>

#include <array>
#include <chrono>
#include <fstream>
#include <functional>
#include <future>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_reading.hpp"
#include "tagnav/io/event_line.hpp"
#include "tagnav/io/event_stream.hpp"
#include "tagnav/io/plausibility.hpp"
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
  double max_time_jump_s = io::StreamGuardOptions{}.max_time_jump_s;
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
  std::string row;
  eval::append_estimates_csv_rows(row, {&estimate, 1});
  return row;
}

// `estimates`: how many were written (with --follow they are not kept: memory stays O(1) in
// the drive's length).
void print_summary(const estimators::RunResult& run, std::size_t estimates, double duration_s,
                   bool json, std::ostream& out) {
  const auto& summary = run.summary;
  if (json) {
    nlohmann::json doc = {{"method", run.method},
                          {"events_total", run.events_total},
                          {"events_used", summary.events_used},
                          {"ignored", summary.ignored},
                          {"rejected", summary.rejected},
                          {"estimates", estimates},
                          {"epochs_without_fix", summary.epochs_without_fix},
                          {"not_started_reason", summary.not_started_reason},
                          {"wall_time_s", run.wall_time_s},
                          {"drive_duration_s", duration_s}};
    out << doc.dump(2) << '\n';
    return;
  }
  out << run.method << ": " << estimates << " estimates, " << summary.epochs_without_fix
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

// A method that produced no estimate from a non-empty input did not start (or never had a
// fix): that is a failure, not a result, so the command says why and exits 1 (issue 12: never
// exit 0 with 0 estimates). Returns whether it failed.
bool report_no_start(const estimators::RunResult& run, std::size_t estimates) {
  if (estimates > 0 || run.events_total == 0) return false;
  std::string why = estimators::no_estimate_reason(run);
  if (why.empty()) why = "no estimate from " + std::to_string(run.events_total) + " events";
  std::cerr << "tagnav: locate: " << run.method << " could not start: " << why << " (docs/methods/"
            << run.method
            << ".md: the inputs it needs, and `initial:` in --config where it takes a start)\n";
  return true;
}

// estimates.csv's text, byte for byte eval::write_estimates_csv's, in the parts written one
// after the other (the header, then the rows). A long run's rows are formatted in two halves
// at once: the second core is idle by then (imu.csv was parsed long before), and the shortest
// round-trip text of ~12 numbers a row is most of the writing (36 000 rows of the 1-hour
// drive). The halves are spans of the run's vector and are written as they are: copying the
// estimates, or joining the texts (the header and a 3.3 MB half were ~15 ms of the 1-hour
// drive's write), cost more than the formatting (fresh pages each time).
std::array<std::string, 3> estimates_text(const std::vector<estimators::Estimate>& estimates) {
  const auto format = [](std::span<const estimators::Estimate> part) {
    std::string text;
    eval::append_estimates_csv_rows(text, part);
    return text;
  };
  std::array<std::string, 3> text;
  text[0] = eval::estimates_csv_header() + "\n";
  constexpr std::size_t kSplitMin = 8192;  // ~1.5 MB of text: a smaller run needs no thread
  if (estimates.size() < kSplitMin) {
    eval::append_estimates_csv_rows(text[0], estimates);
    return text;
  }
  const std::span<const estimators::Estimate> all(estimates);
  const std::size_t middle = estimates.size() / 2;
  std::future<std::string> head = std::async(std::launch::async, format, all.first(middle));
  text[2] = format(all.subspan(middle));
  text[1] = head.get();
  return text;
}

// `-o`: '-' = stdout (as with --follow), else the file, with eval::write_estimates_file's
// messages.
void write_estimates(const std::string& output,
                     const std::vector<estimators::Estimate>& estimates) {
  const std::array<std::string, 3> text = estimates_text(estimates);
  if (output == "-") {
    for (const std::string& part : text) std::cout << part;
    std::cout.flush();
    return;
  }
  std::ofstream out(output, std::ios::binary);
  if (!out) throw Error(output, 0, "", "cannot open for writing");
  for (const std::string& part : text) out << part;
  out.flush();
  if (!out) throw Error(output, 0, "", "write failed");
}

// The complete dataset, or its errors (read_dataset_inputs' report) with the progress line
// erased, so that the terminal shows what it showed when the dataset was read before any
// estimation.
const io::Dataset& finish_reading(io::DatasetReading& reading, Progress& progress) {
  try {
    return reading.finish();
  } catch (...) {
    progress.clear();
    throw;
  }
}

// Batch: the estimator runs while imu.csv (two thirds of a recorded drive's bytes) is still
// being parsed on a second thread (io::DatasetReading, docs/performance.md "Session 11"); the
// estimates are written only once the whole dataset has been read and found valid, so a
// broken file gives read_dataset_inputs' report and no output, as when it was read first.
void run_batch(const LocateOptions& options, GlobalOptions& global) {
  // No method uses the ground truth: groundtruth.csv is for `evaluate` (on the 1-hour drive
  // its 11 MB were a fifth of the read).
  io::DatasetReading reading(options.dataset);
  if (reading.failed_so_far()) (void)reading.finish();  // throws the whole report
  Progress progress(global.quiet, "locate " + options.method);
  std::optional<estimators::RunResult> run;
  std::unique_ptr<ranging::RangingModel> model;
  try {
    // Until the reader's report is in, a failure here (a bad --ranging or --config, the
    // method refusing its options or its input) gives way to the dataset's own errors, which
    // came first when the whole dataset was read before anything else.
    if (!options.ranging.empty()) model = ranging::load_ranging_model_file(options.ranging);
    const estimators::DatasetContext context(reading.dataset(), model.get());
    const YAML::Node config = load_config(options.config);
    const auto estimator = estimators::make_estimator(options.method, context.context(), config);
    run = estimators::run_estimator(*estimator, reading.events(), context.road(),
                                    [&](double fraction) { progress.update(fraction); });
  } catch (...) {
    finish_reading(reading, progress);  // the dataset's errors, if any, instead
    throw;
  }
  const io::Dataset& dataset = finish_reading(reading, progress);
  progress.done();
  write_estimates(options.output, run->estimates);
  const auto [first, last] = io::EventStream(dataset).time_span();
  print_summary(*run, run->estimates.size(), last - first, options.json,
                options.json ? std::cout : std::cerr);
  if (report_no_start(*run, run->estimates.size())) global.exit_code = 1;
}

// Streaming: one event per line on stdin, one estimate row per epoch on the output as soon as
// it exists. Bad lines are reported with their line number and counted, never fatal; every
// event passes io::StreamGuard (the limits `validate` applies to files, time order and the
// maximum forward jump) before it reaches the method.
void run_follow(const LocateOptions& options, GlobalOptions& global) {
  // Synchronised with C stdio (the default), std::cin reads one character per getc call:
  // 37 % of a replayed 1-hour stream's time. Unsynchronised, it reads what the pipe holds
  // into its own buffer (a read() returns as soon as a line is there, so a live feed is not
  // delayed); the estimates are flushed after each epoch as before. Nothing here uses C stdio.
  std::ios::sync_with_stdio(false);
  // Only dataset.yaml and tags.csv: the sensor files of DIR are not the live input.
  const io::Dataset dataset = io::read_dataset_site(options.dataset);
  const std::unique_ptr<ranging::RangingModel> model =
      options.ranging.empty() ? nullptr : ranging::load_ranging_model_file(options.ranging);
  const estimators::DatasetContext context(dataset, model.get());
  const auto estimator =
      estimators::make_estimator(options.method, context.context(), load_config(options.config));
  io::StreamGuardOptions guard_options;
  guard_options.max_time_jump_s = options.max_time_jump_s;
  try {
    guard_options.validate();
  } catch (const Error&) {
    throw Error("", 0, "--max-time-jump", "must be a finite number of seconds > 0");
  }
  io::StreamGuard guard({&dataset.meta, &dataset.tags}, guard_options);
  const io::EventLineParser parser(&dataset.meta);  // gnss_wgs84 lines: about DIR's origin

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
  std::size_t written = 0;
  std::string line;
  std::size_t line_number = 0, skipped_bytes = 0, refused_total = 0;
  std::map<std::string, std::size_t> refused;  // reason -> count, before the method
  double first_t = 0.0;
  const auto start = std::chrono::steady_clock::now();
  auto emit = [&] {
    if (context.road() != nullptr)
      estimators::apply_lane_recognition(*context.road(), fresh, {}, false);
    for (const auto& estimate : fresh) *out << estimate_row(estimate);
    if (!fresh.empty()) out->flush();
    written += fresh.size();  // counted, not kept: a live session may run for hours
    fresh.clear();
  };
  auto refuse = [&](const std::string& reason, const std::string& message) {
    ++refused[reason];
    ++refused_total;
    std::cerr << "tagnav: <stdin>:" << line_number << ": " << message << '\n';
  };
  while (true) {
    const io::LineStatus status = io::read_event_line(std::cin, line, skipped_bytes);
    if (status == io::LineStatus::kEnd) break;
    ++line_number;
    if (status == io::LineStatus::kTooLong) {
      refuse("line too long", "line of " + std::to_string(line.size() + skipped_bytes) +
                                  " bytes longer than " + std::to_string(io::kMaxEventLineBytes) +
                                  " ('" + io::echo_token(line) + "'; line skipped)");
      continue;
    }
    const auto parsed = parser.parse(line);
    if (!parsed.error.empty()) {
      refuse("malformed line", parsed.error + " (line skipped)");
      continue;
    }
    if (!parsed.event) continue;
    if (status == io::LineStatus::kUnterminated) {
      // The input ended inside this line: its last number may be cut ("9.8" of "9.81").
      refuse("cut line at end of input",
             "input ends without a newline: the last line may be cut ('" + io::echo_token(line) +
                 "'; event skipped)");
      continue;
    }
    if (const auto refusal = guard.admit(*parsed.event)) {
      // Time refusals name their field already ("t = 0.2 goes back in time ...").
      const bool named = refusal->message.starts_with(refusal->field + " ");
      refuse(refusal->reason,
             (named ? "" : refusal->field + ": ") + refusal->message + "; event skipped");
      continue;
    }
    if (run.events_total == 0) first_t = io::event_time(*parsed.event);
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
  for (const auto& [reason, count] : refused) run.summary.rejected[reason] += count;
  const double duration = run.events_total > 0 ? guard.last_time() - first_t : 0.0;
  run.events_total += refused_total;
  print_summary(run, written, duration, options.json, options.json ? std::cout : std::cerr);
  if (report_no_start(run, written)) global.exit_code = 1;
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
  command
      ->add_option("DIR", options->dataset,
                   "Dataset directory: dataset.yaml, tags.csv and the sensor files are read "
                   "(groundtruth.csv is not: `tagnav evaluate` scores against it)")
      ->required();
  command->add_option("-m,--method", options->method, "Method name: " + methods)->required();
  command->add_option(
      "-c,--config", options->config,
      "YAML map of the method's options (docs/methods/<method>.md); defaults otherwise. "
      "Common to the fusion methods (fusion-ekf, ukf, fukf, dr, rfid-ekf where it applies; "
      "tight has its own set): sensor switches use_imu, use_wheel, use_compass, use_ranges, "
      "use_gnss (true/false); a start `initial: {time_s, position, yaw, velocity, "
      "sigma_position_m, ...}` (keys per method in its doc) or `initial: {start: "
      "auto|gnss|ranges}` (auto: the first GNSS or multilateration fix); reorder_window_s "
      "(late readings within it are "
      "processed in time order). A method that cannot start exits 1 and says why");
  command->add_option("--ranging", options->ranging,
                      "Ranging model file from `tagnav calibrate` (RSSI -> distance); "
                      "default: the method's own model");
  command
      ->add_option("-o,--output", options->output,
                   "Estimates CSV to write ('-' = stdout; with --json the summary follows "
                   "the estimates there)")
      ->required();
  command->add_flag(
      "--follow", options->follow,
      "Read events from stdin, one per line (imu,t,ax,ay,az,gx,gy,gz | wheel,t,speed | "
      "compass,t,yaw | rfid,t,antenna,tag_id,rssi | range,t,antenna,tag_id,range_m[,sigma] | "
      "gnss,t,x,y,z,sigma_h_m,sigma_v_m,speed_mps,course_rad | gnss_wgs84,t,lat,lon,h,"
      "sigma_h_m,sigma_v_m,speed_mps,course_rad (WGS-84, converted about DIR's origin as "
      "gnss.csv's lat,lon) | odometry,t,speed,yaw_rate; "
      "docs/dataset-format.md) and write estimates as they come; "
      "DIR supplies dataset.yaml and tags.csv (its sensor files are not read). Every event "
      "passes the limits `validate` applies to files; refused lines are reported and counted");
  command
      ->add_option("--max-time-jump", options->max_time_jump_s,
                   "With --follow: largest forward time step [s] between consecutive events; "
                   "an event further ahead is refused, not adopted as the new clock")
      ->capture_default_str();
  command->add_flag("--json", options->json,
                    "Print the run summary as JSON on stdout (with --follow and -o -, the "
                    "estimates come first, then the JSON)");
  command->callback([options, &global] {
    if (options->follow) {
      run_follow(*options, global);
    } else {
      run_batch(*options, global);
    }
  });
}

}  // namespace tagnav::cli
