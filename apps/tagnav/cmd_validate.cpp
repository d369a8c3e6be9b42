// tagnav validate DIR: checks a dataset directory (docs/dataset-format.md) and prints every
// problem as "file:line: field: message", or a one-screen summary when it is valid.

#include <charconv>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_summary.hpp"

namespace tagnav::cli {

namespace {

struct ValidateOptions {
  std::string directory;
  bool json = false;
  bool no_warnings = false;
};

// ----- JSON (flat and small: hand-written, strings escaped per RFC 8259) --------------------

std::string json_string(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "\"";
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (byte < 0x20 || byte >= 0x7f) {
      // Non-ASCII bytes are escaped too: messages quote raw file bytes, which need not be
      // valid UTF-8, and the JSON must stay valid.
      out += "\\u00";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    } else {
      out += c;
    }
  }
  out += '"';
  return out;
}

std::string json_number(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string json_issues(const std::vector<Issue>& issues) {
  std::string out = "[";
  for (std::size_t i = 0; i < issues.size(); ++i) {
    const Issue& issue = issues[i];
    out += i == 0 ? "\n    " : ",\n    ";
    out += "{\"file\": " + json_string(issue.where.file) +
           ", \"line\": " + std::to_string(issue.where.line) +
           ", \"field\": " + json_string(issue.where.field) +
           ", \"message\": " + json_string(issue.message) + "}";
  }
  out += issues.empty() ? "]" : "\n  ]";
  return out;
}

std::string json_summary(const io::Dataset& dataset, const io::DatasetSummary& s) {
  std::ostringstream out;
  out << "{\n    \"format_version\": " << dataset.meta.format_version
      << ",\n    \"t_start\": " << json_number(s.t_start)
      << ",\n    \"t_end\": " << json_number(s.t_end)
      << ",\n    \"duration_s\": " << json_number(s.duration_s) << ",\n    \"sensors\": {";
  for (std::size_t i = 0; i < s.sensors.size(); ++i) {
    const auto& sensor = s.sensors[i];
    out << (i == 0 ? "\n      " : ",\n      ") << json_string(sensor.name)
        << ": {\"present\": " << (sensor.present ? "true" : "false")
        << ", \"records\": " << sensor.records << ", \"t_first\": " << json_number(sensor.t_first)
        << ", \"t_last\": " << json_number(sensor.t_last)
        << ", \"measured_rate_hz\": " << json_number(sensor.measured_rate_hz)
        << ", \"declared_rate_hz\": " << json_number(sensor.declared_rate_hz);
    if (!sensor.note.empty()) out << ", \"note\": " << json_string(sensor.note);
    out << "}";
  }
  out << "\n    },\n    \"tags\": " << s.tags << ",\n    \"rfid_tags_heard\": " << s.rfid_tags_heard
      << ",\n    \"antennas\": " << s.antennas
      << ",\n    \"rfid_antennas_heard\": " << s.rfid_antennas_heard
      << ",\n    \"rssi\": {\"unit\": " << json_string(io::to_string(s.rssi_unit))
      << ", \"min\": " << json_number(s.rssi_min) << ", \"max\": " << json_number(s.rssi_max)
      << "},\n    \"origin\": ";
  if (dataset.meta.origin) {
    out << "{\"latitude_deg\": " << json_number(dataset.meta.origin->latitude_deg)
        << ", \"longitude_deg\": " << json_number(dataset.meta.origin->longitude_deg)
        << ", \"height_m\": " << json_number(dataset.meta.origin->height_m) << "}";
  } else {
    out << "null";
  }
  out << ",\n    \"road\": ";
  if (dataset.meta.road) {
    out << "{\"lanes\": " << s.lanes
        << ", \"width_m\": " << json_number(dataset.meta.road->width_m())
        << ", \"centreline_points\": " << dataset.meta.road->centreline.size()
        << ", \"tunnel_height_m\": " << json_number(dataset.meta.road->height_m) << "}";
  } else {
    out << "null";
  }
  out << "\n  }";
  return out.str();
}

// ----- text ----------------------------------------------------------------------------

std::string fixed(double value, int decimals) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(decimals) << value;
  return out.str();
}

void print_summary(std::ostream& out, const io::Dataset& dataset, const io::DatasetSummary& s) {
  out << "duration   " << fixed(s.duration_s, 3) << " s (t = " << fixed(s.t_start, 3) << " .. "
      << fixed(s.t_end, 3) << ")\n";
  out << "sensor       records   rate [Hz]  declared [Hz]  t first .. last [s]\n";
  for (const auto& sensor : s.sensors) {
    out << "  " << std::left << std::setw(11) << sensor.name << std::right;
    if (!sensor.present) {
      out << "     absent\n";
      continue;
    }
    out << std::setw(9) << sensor.records << std::setw(12) << fixed(sensor.measured_rate_hz, 2)
        << std::setw(15)
        << (sensor.declared_rate_hz > 0.0 ? fixed(sensor.declared_rate_hz, 2) : std::string("-"))
        << "  ";
    if (sensor.records > 0) out << fixed(sensor.t_first, 3) << " .. " << fixed(sensor.t_last, 3);
    if (!sensor.note.empty()) out << "  (" << sensor.note << ")";
    out << '\n';
  }
  out << "tags       " << s.tags << " (" << s.rfid_tags_heard << " heard in rfid.csv)\n";
  out << "antennas   " << s.antennas << " (" << s.rfid_antennas_heard << " used in rfid.csv)\n";
  out << "rssi       " << io::to_string(s.rssi_unit) << ", valid range [" << s.rssi_min << ", "
      << s.rssi_max << "]\n";
  out << "origin     ";
  if (dataset.meta.origin) {
    out << std::setprecision(10) << dataset.meta.origin->latitude_deg << " deg, "
        << dataset.meta.origin->longitude_deg << " deg, " << dataset.meta.origin->height_m
        << " m\n";
  } else {
    out << "none (tags in ENU)\n";
  }
  out << "road       ";
  if (dataset.meta.road) {
    const auto& road = *dataset.meta.road;
    out << s.lanes << " lane(s), " << fixed(road.width_m(), 2) << " m wide, "
        << road.centreline.size() << " centreline points"
        << (road.height_m > 0.0 ? ", tunnel " + fixed(road.height_m, 2) + " m high" : "") << '\n';
  } else {
    out << "not described\n";
  }
}

void run_validate(const ValidateOptions& options, GlobalOptions& global) {
  io::Dataset dataset;
  const io::ValidationReport report = io::validate_dataset(options.directory, &dataset);
  if (!report.ok()) global.exit_code = 1;
  std::ostream& out = std::cout;
  if (options.json) {
    out << "{\n  \"directory\": " << json_string(options.directory)
        << ",\n  \"ok\": " << (report.ok() ? "true" : "false")
        << ",\n  \"errors\": " << json_issues(report.errors) << ",\n  \"warnings\": "
        << json_issues(options.no_warnings ? std::vector<Issue>{} : report.warnings)
        << ",\n  \"summary\": "
        << (report.ok() ? json_summary(dataset, io::summarise(dataset)) : std::string("null"))
        << "\n}\n";
    return;
  }
  for (const auto& issue : report.errors) out << issue.to_string() << '\n';
  if (!options.no_warnings) {
    for (const auto& issue : report.warnings) out << "warning: " << issue.to_string() << '\n';
  }
  if (!report.ok()) {
    out << options.directory << ": INVALID: " << report.errors.size() << " error(s)"
        << (report.warnings.empty() ? ""
                                    : ", " + std::to_string(report.warnings.size()) + " warning(s)")
        << " (at most " << io::kMaxIssuesPerFile << " shown per file)\n";
    return;
  }
  out << options.directory << ": OK (dataset format version " << dataset.meta.format_version
      << ")\n";
  print_summary(out, dataset, io::summarise(dataset));
}

}  // namespace

void add_validate_command(CLI::App& app, GlobalOptions& global) {
  auto options = std::make_shared<ValidateOptions>();
  CLI::App* command = app.add_subcommand(
      "validate",
      "Check a dataset directory (docs/dataset-format.md) and report every problem with file,\n"
      "line and field; print a summary (duration, rates, counts, tags, antennas, RSSI unit)\n"
      "when it is valid.");
  command
      ->add_option("DIR", options->directory,
                   "Dataset directory: dataset.yaml (required), tags.csv, rfid.csv, imu.csv,\n"
                   "wheel.csv, compass.csv, ranges.csv, gnss.csv, odometry.csv,\n"
                   "groundtruth.csv (optional)")
      ->required();
  command->add_flag("--json", options->json,
                    "Print the errors, warnings and summary as one JSON object on stdout");
  command->add_flag("--no-warnings", options->no_warnings,
                    "Do not list warnings (absent sensor files, unknown columns, ...)");
  command->footer(
      "Output: one line per problem, 'FILE:LINE: FIELD: MESSAGE' (warnings prefixed\n"
      "'warning: '); at most " +
      std::to_string(io::kMaxIssuesPerFile) +
      " problems are listed per file, then a '... N more' count.\n"
      "Checks: YAML keys/types/ranges and format version; CSV headers, field counts, numbers\n"
      "(NaN/Inf rejected), time order, plausible values (e.g. |speed| <= 100 m/s), tag ids\n"
      "unique and known, antenna indices declared, RSSI within the declared range.\n"
      "Exit status: 0 valid (warnings allowed), 1 errors found, 2 usage error.\n"
      "Example: tagnav validate tests/data/valid_small");
  command->callback([options, &global] { run_validate(*options, global); });
}

}  // namespace tagnav::cli
