#pragma once
// Internal to tagnav_report: the escaping and number formatting every report writer shares
// (HTML run report, experiment README/Markdown, CSV, gnuplot scripts, report.html).

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>

namespace tagnav::report::detail {

/// Text for HTML element content and attribute values: & < > " escaped.
[[nodiscard]] std::string escape_html(std::string_view text);

/// JSON for inside a <script> element: "</" becomes "<\/" (it would close the element) and
/// "<!" becomes "\u003c!" ("<!--" would switch the parser into script-escaped states).
[[nodiscard]] std::string script_safe(const nlohmann::json& value);

/// Shortest decimal text that reads back as exactly `value` (std::to_chars), as src/io writes
/// doubles; "nan", "inf", "-inf" for non-finite values.
[[nodiscard]] std::string shortest_double(double value);

/// `value` with `decimals` digits after the point (printf %.*f); "–" (U+2013) for NaN.
[[nodiscard]] std::string fixed_double(double value, int decimals);

/// One CSV field, quoted per RFC 4180 when it contains a comma, a double quote, CR or LF
/// (inner quotes doubled), or leading/trailing white space a reader might trim.
[[nodiscard]] std::string csv_field(std::string_view text);

/// Text for one line of Markdown (a heading or a table cell): '|' escaped as "\\|" (it would
/// end a cell), line breaks turned into spaces.
[[nodiscard]] std::string markdown_inline(std::string_view text);

}  // namespace tagnav::report::detail
