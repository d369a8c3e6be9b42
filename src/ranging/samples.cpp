// Calibration sample files: `distance,rssi[,tag_id]` CSV (docs/methods/ranging.md).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "model_text.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::ranging {
namespace {

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

enum class Column { kDistance, kRssi, kTagId };

// A decimal number with an optional leading '+' ("+17", as spreadsheets write it); the whole
// field must be consumed. Out of range (1e400) is told apart from not a number.
std::string parse_number(std::string_view field, double& value) {
  std::string_view digits = field;
  if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+') {
    digits.remove_prefix(1);
  }
  const char* end = digits.data() + digits.size();
  const auto r = std::from_chars(digits.data(), end, value);
  if (r.ec == std::errc::result_out_of_range && r.ptr == end) {
    return "'" + std::string(field) + "' is out of range for a double";
  }
  if (r.ec != std::errc() || r.ptr != end || digits.empty()) {
    return "expected a number, found '" + std::string(field) + "'";
  }
  return {};
}

// A UTF-8 byte order mark (spreadsheet exports) before the header would otherwise be part of
// the first column's name.
constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

}  // namespace

SampleSet read_samples_csv(std::istream& in, const std::string& source_name) {
  SampleSet set;
  set.source = source_name;
  std::vector<Column> columns;
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    std::string_view content = trim(text);
    if (line == 1 && content.substr(0, kUtf8Bom.size()) == kUtf8Bom) {
      content = trim(content.substr(kUtf8Bom.size()));
    }
    if (content.empty() || content.front() == '#') continue;
    const auto fields = split(content);
    if (columns.empty()) {
      bool seen[3] = {false, false, false};
      for (const auto name : fields) {
        Column c;
        if (name == "distance")
          c = Column::kDistance;
        else if (name == "rssi")
          c = Column::kRssi;
        else if (name == "tag_id")
          c = Column::kTagId;
        else {
          throw Error(source_name, line, std::string(name),
                      "unknown column (expected header 'distance,rssi[,tag_id]')");
        }
        if (seen[static_cast<int>(c)])
          throw Error(source_name, line, std::string(name), "duplicate column");
        seen[static_cast<int>(c)] = true;
        columns.push_back(c);
      }
      if (!seen[0] || !seen[1]) {
        throw Error(source_name, line, seen[0] ? "rssi" : "distance",
                    "missing column (expected header 'distance,rssi[,tag_id]')");
      }
      continue;
    }
    if (fields.size() != columns.size()) {
      throw Error(source_name, line, "",
                  "expected " + std::to_string(columns.size()) + " comma-separated fields, found " +
                      std::to_string(fields.size()));
    }
    Sample sample;
    sample.line = line;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const auto field = fields[i];
      const char* end = field.data() + field.size();
      if (columns[i] == Column::kTagId) {
        io::TagId id = 0;
        const auto r = std::from_chars(field.data(), end, id);
        if (r.ec != std::errc() || r.ptr != end || field.empty()) {
          throw Error(source_name, line, "tag_id",
                      "expected a non-negative integer, found '" + std::string(field) + "'");
        }
        sample.tag_id = id;
        continue;
      }
      const char* name = columns[i] == Column::kDistance ? "distance" : "rssi";
      double value = 0.0;
      if (const std::string problem = parse_number(field, value); !problem.empty()) {
        throw Error(source_name, line, name, problem);
      }
      (columns[i] == Column::kDistance ? sample.distance : sample.rssi) = value;
    }
    set.samples.push_back(sample);
  }
  if (columns.empty()) {
    throw Error(source_name, line, "", "no header row (expected 'distance,rssi[,tag_id]')");
  }
  validate_samples(set);
  return set;
}

SampleSet read_samples_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, 0, "", "cannot open sample file");
  return read_samples_csv(in, path);
}

void write_samples_csv(std::ostream& out, const std::vector<Sample>& samples) {
  const bool with_tags = std::any_of(samples.begin(), samples.end(),
                                     [](const Sample& s) { return s.tag_id.has_value(); });
  out << (with_tags ? "distance,rssi,tag_id\n" : "distance,rssi\n");
  for (const Sample& s : samples) {
    out << detail::format_double(s.distance) << ',' << detail::format_double(s.rssi);
    if (with_tags) out << ',' << (s.tag_id ? std::to_string(*s.tag_id) : std::string("0"));
    out << '\n';
  }
}

void validate_samples(const SampleSet& set) {
  for (const Sample& s : set.samples) {
    if (!std::isfinite(s.distance)) {
      throw Error(set.source, s.line, "distance", "not a finite number");
    }
    if (!std::isfinite(s.rssi)) throw Error(set.source, s.line, "rssi", "not a finite number");
    // Both model families refuse the same distances: log models need log10 d, and a
    // distance of 0 (antenna on the tag) or beyond any RFID link is a unit or column mix-up.
    if (!(s.distance > 0.0) || s.distance > kMaxSampleDistance_m) {
      std::ostringstream what;
      what << "distance must be > 0 m and <= " << kMaxSampleDistance_m << " m, found "
           << s.distance;
      throw Error(set.source, s.line, "distance", what.str());
    }
  }
  if (set.samples.size() < 3) {
    throw Error(set.source, 0, "",
                "need at least 3 samples to fit a ranging model, found " +
                    std::to_string(set.samples.size()));
  }
  const double first = set.samples.front().rssi;
  if (std::all_of(set.samples.begin(), set.samples.end(),
                  [&](const Sample& s) { return s.rssi == first; })) {
    std::ostringstream what;
    what << "all " << set.samples.size() << " samples have the same RSSI (" << first
         << "): distance cannot be learnt from it";
    throw Error(set.source, 0, "rssi", what.str());
  }
  const double first_distance = set.samples.front().distance;
  if (std::all_of(set.samples.begin(), set.samples.end(),
                  [&](const Sample& s) { return s.distance == first_distance; })) {
    std::ostringstream what;
    what << "all " << set.samples.size() << " samples are at the same distance (" << first_distance
         << " m, line " << set.samples.front().line
         << "): RSSI vs distance cannot be learnt from one distance";
    throw Error(set.source, set.samples.front().line, "distance", what.str());
  }
}

}  // namespace tagnav::ranging
