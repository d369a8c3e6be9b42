#include "tagnav/eval/estimates_io.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <istream>
#include <iterator>
#include <optional>
#include <ostream>
#include <string_view>

#include "tagnav/core/error.hpp"
#include "tagnav/io/text_fields.hpp"

namespace tagnav::eval {
namespace {

using estimators::Estimate;

enum Column : int {
  kT,
  kX,
  kY,
  kZ,
  kVx,
  kVy,
  kYaw,
  kCovXx,
  kCovXy,
  kCovYy,
  kLane,
  kLaneProb,
  kSignals,
  kColumnCount
};
constexpr std::array<std::string_view, kColumnCount> kColumnNames = {
    "t",      "x",      "y",      "z",    "vx",        "vy",          "yaw",
    "cov_xx", "cov_xy", "cov_yy", "lane", "lane_prob", "signals_used"};

using io::text::append_double;

void append_integer(std::string& out, long long value) { io::text::append_int(out, value); }

class RowReader {
 public:
  RowReader(const std::string& source, std::size_t line) : source_(source), line_(line) {}

  [[noreturn]] void fail(std::string_view column, const std::string& message) const {
    throw Error(source_, line_, std::string(column), message);
  }

  std::optional<double> number(std::string_view field, std::string_view column) const {
    if (field.empty()) return std::nullopt;
    double value = 0.0;
    const io::text::NumberStatus status = io::text::parse_double(field, value);
    if (status == io::text::NumberStatus::kNonFinite) {
      fail(column, "expected a finite number, got '" + std::string(field) + "'");
    }
    if (status != io::text::NumberStatus::kOk) {
      fail(column, "expected a number, got '" + std::string(field) + "'");
    }
    return value;
  }

  double required(std::string_view field, std::string_view column) const {
    const std::optional<double> value = number(field, column);
    if (!value) fail(column, "value required");
    return *value;
  }

  std::optional<long long> integer(std::string_view field, std::string_view column) const {
    if (field.empty()) return std::nullopt;
    std::int64_t value = 0;
    if (io::text::parse_int(field, value) != io::text::NumberStatus::kOk) {
      fail(column, "expected an integer, got '" + std::string(field) + "'");
    }
    return static_cast<long long>(value);
  }

 private:
  const std::string& source_;
  std::size_t line_;
};

}  // namespace

const std::string& estimates_csv_header() {
  static const std::string header = [] {
    std::string text;
    for (const auto name : kColumnNames) text += (text.empty() ? "" : ",") + std::string(name);
    return text;
  }();
  return header;
}

// The longest row (13 fields of up to 24 characters) is under 330 bytes; a typical one is
// ~190 (the 1-hour drive's 6.7 MB / 36,000 rows). Reserving the typical size once saves the
// string's doublings, each a copy into freshly faulted pages.
constexpr std::size_t kTypicalRowBytes = 200;

void append_estimates_csv_rows(std::string& text, std::span<const Estimate> estimates) {
  text.reserve(text.size() + estimates.size() * kTypicalRowBytes);
  for (const Estimate& estimate : estimates) {
    append_double(text, estimate.t);
    for (int axis = 0; axis < 3; ++axis) {
      text += ',';
      append_double(text, estimate.position[axis]);
    }
    for (int axis = 0; axis < 2; ++axis) {
      text += ',';
      if (estimate.has_velocity) append_double(text, estimate.velocity[axis]);
    }
    text += ',';
    if (estimate.has_yaw) append_double(text, estimate.yaw);
    const std::array<double, 3> covariance = {estimate.covariance(0, 0), estimate.covariance(0, 1),
                                              estimate.covariance(1, 1)};
    for (const double value : covariance) {
      text += ',';
      if (estimate.has_covariance) append_double(text, value);
    }
    text += ',';
    if (estimate.lane >= 0) append_integer(text, estimate.lane);
    text += ',';
    if (estimate.lane >= 0) append_double(text, estimate.lane_prob);
    text += ',';
    append_integer(text, estimate.signals_used);
    text += '\n';
  }
}

void write_estimates_csv(std::ostream& out, const std::vector<Estimate>& estimates) {
  std::string text = estimates_csv_header() + "\n";
  append_estimates_csv_rows(text, estimates);
  out << text;
}

void write_estimates_file(const std::string& path, const std::vector<Estimate>& estimates) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path, 0, "", "cannot open for writing");
  write_estimates_csv(out, estimates);
  out.flush();
  if (!out) throw Error(path, 0, "", "write failed");
}

std::vector<Estimate> read_estimates_csv(std::istream& in, const std::string& source_name) {
  std::vector<Estimate> estimates;
  std::array<int, kColumnCount> index{};
  index.fill(-1);
  std::size_t header_fields = 0;
  bool have_header = false;
  // The lines and fields of io's one reader (text_fields.hpp): blank and '#' lines skipped,
  // CR/LF and a byte-order mark handled, fields trimmed.
  const std::string content{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  io::text::LineScanner lines(content);
  std::string_view line;
  std::vector<std::string_view> fields;
  while (lines.next(line)) {
    const std::size_t line_number = lines.line();
    const std::string_view text = io::text::trim(line);
    fields.clear();
    io::text::split(text, ',', [&](const io::text::Field& f) { fields.push_back(f.text); });
    if (!have_header) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        for (int c = 0; c < kColumnCount; ++c) {
          if (fields[i] != kColumnNames[static_cast<std::size_t>(c)]) continue;
          if (index[static_cast<std::size_t>(c)] >= 0) {
            throw Error(source_name, line_number, std::string(fields[i]), "column given twice");
          }
          index[static_cast<std::size_t>(c)] = static_cast<int>(i);
        }
      }
      for (const int required : {kT, kX, kY}) {
        if (index[static_cast<std::size_t>(required)] < 0) {
          throw Error(source_name, line_number,
                      std::string(kColumnNames[static_cast<std::size_t>(required)]),
                      "missing column (header must name t, x, y; got '" + std::string(text) + "')");
        }
      }
      header_fields = fields.size();
      have_header = true;
      continue;
    }
    const RowReader row(source_name, line_number);
    if (fields.size() != header_fields) {
      row.fail("", "expected " + std::to_string(header_fields) + " fields as in the header, got " +
                       std::to_string(fields.size()));
    }
    auto field = [&](int column) -> std::string_view {
      const int i = index[static_cast<std::size_t>(column)];
      return i < 0 ? std::string_view() : fields[static_cast<std::size_t>(i)];
    };
    auto name = [](int column) { return kColumnNames[static_cast<std::size_t>(column)]; };
    Estimate estimate;
    estimate.t = row.required(field(kT), name(kT));
    estimate.position.x() = row.required(field(kX), name(kX));
    estimate.position.y() = row.required(field(kY), name(kY));
    if (index[kZ] >= 0) estimate.position.z() = row.required(field(kZ), name(kZ));
    const auto vx = row.number(field(kVx), name(kVx));
    const auto vy = row.number(field(kVy), name(kVy));
    if (vx.has_value() != vy.has_value())
      row.fail(vx ? name(kVy) : name(kVx), "vx and vy must be given together");
    if (vx) {
      estimate.has_velocity = true;
      estimate.velocity = Eigen::Vector2d(*vx, *vy);
    }
    if (const auto yaw = row.number(field(kYaw), name(kYaw))) {
      estimate.has_yaw = true;
      estimate.yaw = *yaw;
    }
    const auto xx = row.number(field(kCovXx), name(kCovXx));
    const auto xy = row.number(field(kCovXy), name(kCovXy));
    const auto yy = row.number(field(kCovYy), name(kCovYy));
    const int given = int{xx.has_value()} + int{xy.has_value()} + int{yy.has_value()};
    if (given != 0 && given != 3)
      row.fail(name(kCovXx), "cov_xx, cov_xy and cov_yy must be given together");
    if (given == 3) {
      if (*xx < 0.0 || *yy < 0.0 || *xy * *xy > *xx * *yy * (1.0 + 1e-9)) {
        row.fail(name(kCovXx), "covariance must be positive semi-definite");
      }
      estimate.has_covariance = true;
      estimate.covariance << *xx, *xy, *xy, *yy;
    }
    if (const auto lane = row.integer(field(kLane), name(kLane))) {
      if (*lane < -1 || *lane > 1000)
        row.fail(name(kLane), "expected a lane index >= 0 (or -1 / empty for none)");
      estimate.lane = static_cast<int>(*lane);
    }
    if (const auto probability = row.number(field(kLaneProb), name(kLaneProb))) {
      if (*probability < 0.0 || *probability > 1.0)
        row.fail(name(kLaneProb), "expected a probability in [0, 1]");
      estimate.lane_prob = *probability;
    }
    if (const auto signals = row.integer(field(kSignals), name(kSignals))) {
      if (*signals < 0 || *signals > 100000000) row.fail(name(kSignals), "expected a count >= 0");
      estimate.signals_used = static_cast<int>(*signals);
    }
    if (!estimates.empty() && estimate.t < estimates.back().t) {
      row.fail(name(kT), "time goes backwards (previous row has t = " +
                             std::to_string(estimates.back().t) + ")");
    }
    estimates.push_back(estimate);
  }
  if (!have_header)
    throw Error(source_name, lines.line(), "", "empty file: expected a header row with t, x, y");
  return estimates;
}

std::vector<Estimate> read_estimates_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, 0, "", "cannot open estimates file");
  return read_estimates_csv(in, path);
}

}  // namespace tagnav::eval
