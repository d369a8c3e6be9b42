// validate(Figure) / validate(Table): the shape checks every writer relies on. Figures and
// tables are built by code (tagnav reproduce), so a broken one is a programmer error
// (tagnav::InternalError), not bad user input.
#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/report/figure.hpp"
#include "text_format.hpp"

namespace tagnav::report {
namespace {

// Ids become file stems and HTML element ids, so they stay within a portable alphabet.
bool valid_id(const std::string& id) {
  return !id.empty() && std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

// A mean over seeds lies within their min..max in real arithmetic, but floating-point summation
// can put it a few ulps outside (the mean of three 0.1 is 0.10000000000000002). Relative to the
// spread's magnitude, 1e-9 accepts that rounding for any practical number of seeds (error about
// n * 1.1e-16) and still rejects a wrong or swapped bound.
constexpr double kSpreadRoundingTolerance = 1e-9;

// Decimals beyond 17 add no information to a double and printf would pad with noise.
constexpr int kMaxPrecision = 17;

void check_series(const std::string& where, const Series& series) {
  TAGNAV_CHECK(!series.name.empty(), where + ": a series needs a name (legend and CSV key)");
  const std::string in = where + ", series '" + series.name + "'";
  TAGNAV_CHECK(series.x.size() == series.y.size(),
               in + ": x has " + std::to_string(series.x.size()) + " values, y has " +
                   std::to_string(series.y.size()));
  TAGNAV_CHECK(series.y_low.empty() == series.y_high.empty(),
               in + ": give both y_low and y_high (a spread) or neither");
  TAGNAV_CHECK(series.y_low.empty() || series.y_low.size() == series.y.size(),
               in + ": y_low has " + std::to_string(series.y_low.size()) + " values, y has " +
                   std::to_string(series.y.size()));
  TAGNAV_CHECK(series.y_high.empty() || series.y_high.size() == series.y.size(),
               in + ": y_high has " + std::to_string(series.y_high.size()) + " values, y has " +
                   std::to_string(series.y.size()));
  for (std::size_t i = 0; i < series.x.size(); ++i) {
    TAGNAV_CHECK(std::isfinite(series.x[i]),
                 in + ": x[" + std::to_string(i) + "] is not finite (only y may be NaN)");
    if (series.y_low.empty()) continue;
    const double low = series.y_low[i], y = series.y[i], high = series.y_high[i];
    // NaN anywhere means "no value" there; ordering is checked where all three exist.
    if (std::isnan(low) || std::isnan(y) || std::isnan(high)) continue;
    const double slack =
        kSpreadRoundingTolerance * std::max({std::abs(low), std::abs(y), std::abs(high)});
    TAGNAV_CHECK(low - slack <= y && y <= high + slack,
                 in + ": point " + std::to_string(i) + " needs y_low <= y <= y_high, got " +
                     detail::shortest_double(low) + ", " + detail::shortest_double(y) + ", " +
                     detail::shortest_double(high));
  }
}

}  // namespace

void validate(const Figure& figure) {
  TAGNAV_CHECK(valid_id(figure.id), "figure id '" + figure.id + "' must match [a-z0-9_-]+");
  const std::string where = "figure '" + figure.id + "'";
  TAGNAV_CHECK(!figure.series.empty(), where + " has no series");
  std::set<std::string> names;
  for (const auto& series : figure.series) {
    check_series(where, series);
    TAGNAV_CHECK(names.insert(series.name).second,
                 where + ": two series are named '" + series.name + "' (CSV rows would merge)");
  }
}

void validate(const Table& table) {
  TAGNAV_CHECK(valid_id(table.id), "table id '" + table.id + "' must match [a-z0-9_-]+");
  const std::string where = "table '" + table.id + "'";
  TAGNAV_CHECK(!table.columns.empty(), where + " has no columns");
  TAGNAV_CHECK(table.precision >= 0 && table.precision <= kMaxPrecision,
               where + ": precision " + std::to_string(table.precision) + " is outside 0.." +
                   std::to_string(kMaxPrecision));
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    TAGNAV_CHECK(table.rows[r].size() == table.columns.size(),
                 where + ": row " + std::to_string(r) + " has " +
                     std::to_string(table.rows[r].size()) + " cells for " +
                     std::to_string(table.columns.size()) + " columns");
  }
}

}  // namespace tagnav::report
