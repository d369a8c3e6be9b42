#pragma once
// Internal to tagnav_io: allocation-free number parsing straight from string_views and the
// deterministic number printing the writer relies on (byte-identical output).

#include <cstdint>
#include <string>
#include <string_view>

namespace tagnav::io::detail {

/// Outcome of parsing one field.
enum class NumberStatus {
  kOk,
  kEmpty,       ///< nothing but white space
  kBad,         ///< not a number, or trailing characters
  kNonFinite,   ///< parsed as NaN or +-Inf
  kOutOfRange,  ///< does not fit the target type
};

/// Strips spaces and tabs at both ends.
[[nodiscard]] std::string_view trim(std::string_view text) noexcept;

/// Decimal floating point (std::from_chars general format, optional leading '+'); the whole
/// field must be consumed. NaN and Inf are reported as kNonFinite.
[[nodiscard]] NumberStatus parse_double(std::string_view text, double& out) noexcept;
/// Decimal integer, optional sign.
[[nodiscard]] NumberStatus parse_int(std::string_view text, std::int64_t& out) noexcept;
/// Non-negative decimal integer.
[[nodiscard]] NumberStatus parse_uint(std::string_view text, std::uint64_t& out) noexcept;

/// Appends the shortest decimal text that reads back as exactly `value` (std::to_chars).
void append_double(std::string& out, double value);
void append_int(std::string& out, std::int64_t value);
void append_uint(std::string& out, std::uint64_t value);
/// append_double into a fresh string.
[[nodiscard]] std::string format_double(double value);

/// A field quoted for an error message: at most 40 characters, non-printable bytes as \xHH,
/// so garbage input cannot garble the terminal.
[[nodiscard]] std::string quote(std::string_view text);

}  // namespace tagnav::io::detail
