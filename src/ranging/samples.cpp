// Calibration sample files: `distance,rssi[,tag_id]` CSV (docs/methods/ranging.md). Lines,
// fields and numbers are read by the library's one reader (tagnav/io/text_fields.hpp): a
// UTF-8 byte-order mark, CR before LF, blanks around fields, '#' comment lines and a leading
// '+' are handled as in the dataset files.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <istream>
#include <iterator>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "model_text.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/io/text_fields.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::ranging {
namespace {

namespace text = io::text;

enum class Column { kDistance, kRssi, kTagId };

constexpr std::size_t kMaxColumns = 3;  // distance, rssi, tag_id: each at most once

// A decimal number (optional leading '+', as spreadsheets write it); the whole field must be
// consumed. Out of range (1e400) and non-finite (nan) are told apart from not a number.
double parse_number(std::string_view field, const std::string& source, std::size_t line,
                    const char* name) {
  double value = 0.0;
  switch (text::parse_double(field, value)) {
    case text::NumberStatus::kOk:
      return value;
    case text::NumberStatus::kNonFinite:
      throw Error(source, line, name, "not a finite number");
    case text::NumberStatus::kOutOfRange:
      throw Error(source, line, name, "'" + std::string(field) + "' is out of range for a double");
    case text::NumberStatus::kEmpty:
    case text::NumberStatus::kBad:
      break;
  }
  throw Error(source, line, name, "expected a number, found '" + std::string(field) + "'");
}

}  // namespace

SampleSet read_samples_csv(std::istream& in, const std::string& source_name) {
  SampleSet set;
  set.source = source_name;
  const std::string content{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  text::LineScanner lines(content);
  std::vector<Column> columns;
  std::string_view row;
  while (lines.next(row)) {
    const std::size_t line = lines.line();
    if (columns.empty()) {
      bool seen[kMaxColumns] = {false, false, false};
      text::split(row, ',', [&](const text::Field& field) {
        const std::string_view name = field.text;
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
      });
      if (!seen[0] || !seen[1]) {
        throw Error(source_name, line, seen[0] ? "rssi" : "distance",
                    "missing column (expected header 'distance,rssi[,tag_id]')");
      }
      continue;
    }
    std::array<std::string_view, kMaxColumns> values;
    const std::size_t fields = text::split(row, ',', [&](const text::Field& field) {
      if (field.index < values.size()) values[field.index] = field.text;
    });
    if (fields != columns.size()) {
      throw Error(source_name, line, "",
                  "expected " + std::to_string(columns.size()) + " comma-separated fields, found " +
                      std::to_string(fields));
    }
    Sample sample;
    sample.line = line;
    for (std::size_t i = 0; i < columns.size(); ++i) {
      const std::string_view value = values[i];
      switch (columns[i]) {
        case Column::kTagId: {
          std::uint64_t id = 0;
          if (text::parse_uint(value, id) != text::NumberStatus::kOk) {
            throw Error(source_name, line, "tag_id",
                        "expected a non-negative integer, found '" + std::string(value) + "'");
          }
          sample.tag_id = id;
          break;
        }
        case Column::kDistance:
          sample.distance = parse_number(value, source_name, line, "distance");
          break;
        case Column::kRssi:
          sample.rssi = parse_number(value, source_name, line, "rssi");
          break;
      }
    }
    set.samples.push_back(sample);
  }
  if (columns.empty()) {
    throw Error(source_name, lines.line(), "", "no header row (expected 'distance,rssi[,tag_id]')");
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
