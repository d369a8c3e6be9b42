#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "summary.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/io/text_fields.hpp"

namespace tagnav::bound {
namespace {

constexpr const char* kColumns =
    "t,along_m,cross_m,horizontal_m,smooth_along_m,smooth_cross_m,smooth_horizontal_m,speed_mps,"
    "yaw_rad,readings";
constexpr std::size_t kColumnCount = 10;

// The comma-separated fields of a line, trimmed (io's one field reader, text_fields.hpp).
std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> out;
  io::text::split(line, ',', [&](const io::text::Field& f) { out.emplace_back(f.text); });
  return out;
}

}  // namespace

void write_bound_csv(const BoundResult& result, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw Error(path, 0, "", "cannot write the bound CSV");
  out << "# tagnav bound v" << kBoundCsvVersion << "\n";
  out << "# posterior Cramer-Rao bound, 1-sigma [m, m/s, rad]; docs/bound.md\n";
  out << "# source: " << result.source << "\n";
  char buffer[512];
  std::snprintf(buffer, sizeof buffer,
                "# reading: sigma_eq_db %.6g, fisher_per_db2 %.6g, gaussian_sigma_db %.6g, used "
                "%zu, skipped %zu\n",
                result.reading.sigma_eq_db, result.reading.fisher_per_db2,
                result.reading.gaussian_sigma_db, result.readings_used, result.readings_skipped);
  out << buffer << kColumns << "\n";
  for (const auto& e : result.epochs) {
    std::snprintf(buffer, sizeof buffer, "%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%zu\n", e.t,
                  e.along_m, e.cross_m, e.horizontal_m, e.smooth_along_m, e.smooth_cross_m,
                  e.smooth_horizontal_m, e.speed_mps, e.yaw_rad, e.readings);
    out << buffer;
  }
  if (!out) throw Error(path, 0, "", "error while writing the bound CSV");
}

BoundResult read_bound_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, 0, "", "cannot open the bound CSV");
  BoundResult result;
  std::string line;
  std::size_t number = 0;
  bool version_seen = false;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string tag = "# tagnav bound v";
      if (line.rfind(tag, 0) == 0) {
        if (line.substr(tag.size()) != std::to_string(kBoundCsvVersion)) {
          throw Error(
              path, number, "version",
              "unsupported bound CSV version (expected v" + std::to_string(kBoundCsvVersion) + ")");
        }
        version_seen = true;
      } else if (line.rfind("# source: ", 0) == 0) {
        result.source = line.substr(10);
      }
      continue;
    }
    if (!header_seen) {
      if (!version_seen) {
        throw Error(path, number, "version", "expected the first line '# tagnav bound v1'");
      }
      if (line != kColumns) {
        throw Error(path, number, "header", std::string("expected the columns ") + kColumns);
      }
      header_seen = true;
      continue;
    }
    const auto cells = split(line);
    if (cells.size() != kColumnCount) {
      throw Error(path, number, "", "expected " + std::to_string(kColumnCount) + " columns");
    }
    static const std::vector<std::string> names = split(kColumns);
    double values[kColumnCount];
    for (std::size_t i = 0; i < kColumnCount; ++i) {
      const std::string& cell = cells[i];
      if (io::text::parse_double(cell, values[i]) != io::text::NumberStatus::kOk ||
          (i > 0 && values[i] < 0.0)) {
        throw Error(path, number, names[i],
                    "expected a finite number" + std::string(i > 0 ? " >= 0" : "") + ", got '" +
                        cell + "'");
      }
    }
    if (!result.epochs.empty() && !(values[0] > result.epochs.back().t)) {
      throw Error(path, number, "t", "times must increase");
    }
    EpochBound e;
    e.t = values[0];
    e.along_m = values[1];
    e.cross_m = values[2];
    e.horizontal_m = values[3];
    e.smooth_along_m = values[4];
    e.smooth_cross_m = values[5];
    e.smooth_horizontal_m = values[6];
    e.speed_mps = values[7];
    e.yaw_rad = values[8];
    e.readings = static_cast<std::size_t>(values[9]);
    result.epochs.push_back(e);
  }
  if (!header_seen) throw Error(path, number, "header", "no bound rows (header missing)");
  detail::summarise(result, 0.0, -1.0);
  return result;
}

}  // namespace tagnav::bound
