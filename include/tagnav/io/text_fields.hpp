#pragma once
/// \file
/// The one strict number and field reader of the library (issue 12): the dataset CSV files,
/// `--follow` event lines, calibration sample files and ranging model files all parse numbers
/// and split lines with these functions, so that "what is a number" has one answer:
///
/// - a decimal number in std::from_chars' general format (`12`, `-0.5`, `.5`, `1e-3`), with
///   an optional leading '+' (spreadsheets write it), spaces and tabs around it ignored, and
///   the whole field consumed (`0.1x` is not a number);
/// - NaN and infinities are told apart from malformed text (kNonFinite), and so are numbers
///   beyond a double (`1e400`: kOutOfRange), so messages can say which;
/// - no locale, no allocation, no exceptions.
///
/// Lines: a UTF-8 byte-order mark at the start of a text is skipped, a CR before the LF is not
/// part of the line, and lines that are blank or whose first non-blank character is '#' carry
/// no data. A last line without its newline is reported (LineScanner::terminated()) so that a
/// reader can refuse a file cut inside a row.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>

namespace tagnav::io::text {

/// Outcome of parsing one field.
enum class NumberStatus {
  kOk,
  kEmpty,       ///< nothing but blanks
  kBad,         ///< not a number, or trailing characters
  kNonFinite,   ///< parsed as NaN or +-Inf (the value is stored)
  kOutOfRange,  ///< does not fit the target type (e.g. 1e400 for a double)
};

/// A UTF-8 byte-order mark, skipped at the start of a text (spreadsheet exports write it).
inline constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

/// Space or tab: what a field may carry around its value.
[[nodiscard]] constexpr bool is_blank(char c) noexcept { return c == ' ' || c == '\t'; }

/// Strips spaces and tabs at both ends.
[[nodiscard]] constexpr std::string_view trim(std::string_view text) noexcept {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

/// Decimal floating point as described above; `out` holds the value for kOk and kNonFinite.
[[nodiscard]] NumberStatus parse_double(std::string_view text, double& out) noexcept;
/// Decimal integer with an optional sign ('+' or '-').
[[nodiscard]] NumberStatus parse_int(std::string_view text, std::int64_t& out) noexcept;
/// Non-negative decimal integer (optional '+'; a '-' is kBad).
[[nodiscard]] NumberStatus parse_uint(std::string_view text, std::uint64_t& out) noexcept;

/// The fast path of the dataset reader: when a finite number in the format above (without
/// '+' or blanks) starts at `begin` and ends at `separator` or at `end`, stores it in `out`
/// and returns the end of its text; otherwise returns nullptr and the caller takes the field
/// apart the slow way (split + parse_double, which then names what is wrong). A field this
/// accepts is accepted by parse_double with the same value, and vice versa for every field
/// without '+' or blanks.
[[nodiscard]] inline const char* scan_double(const char* begin, const char* end, char separator,
                                             double& out) noexcept {
  if (begin == end) return nullptr;
  const char c = *begin;
  if (!(static_cast<unsigned char>(c - '0') < 10 || c == '-' || c == '.')) return nullptr;
  const auto [ptr, ec] = std::from_chars(begin, end, out, std::chars_format::general);
  if (ec != std::errc() || (ptr != end && *ptr != separator) || !std::isfinite(out)) {
    return nullptr;
  }
  return ptr;
}

/// One field of a line.
struct Field {
  std::string_view text;   ///< trimmed (blanks removed at both ends)
  std::size_t index = 0;   ///< 0-based position among the line's fields
  std::size_t offset = 0;  ///< byte offset of the (untrimmed) field's start in the line
};

/// Calls on_field(const Field&) for each `separator`-separated field of `line`, in order;
/// returns the number of fields (1 for an empty line: one empty field). No quoting: no tagnav
/// field contains a separator.
template <class OnField>
std::size_t split(std::string_view line, char separator, OnField&& on_field) {
  const char* const start = line.data();
  const char* begin = start;
  const char* const end = start + line.size();
  std::size_t index = 0;
  while (true) {
    // memchr is vectorised in glibc; a byte loop was slower on 100 MB files.
    const auto* found = static_cast<const char*>(
        std::memchr(begin, separator, static_cast<std::size_t>(end - begin)));
    const char* field_end = found != nullptr ? found : end;
    on_field(Field{trim(std::string_view(begin, static_cast<std::size_t>(field_end - begin))),
                   index, static_cast<std::size_t>(begin - start)});
    ++index;
    if (found == nullptr) return index;
    begin = found + 1;
  }
}

/// Calls on_token(const Field&) for each run of non-blank characters of `line` (blanks here:
/// space, tab, CR, vertical tab, form feed); returns the number of tokens. For "key value"
/// lines (ranging model files).
template <class OnToken>
std::size_t split_blanks(std::string_view line, OnToken&& on_token) {
  const auto blank = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
  };
  std::size_t count = 0;
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && blank(line[i])) ++i;
    if (i == line.size()) return count;
    const std::size_t first = i;
    while (i < line.size() && !blank(line[i])) ++i;
    on_token(Field{line.substr(first, i - first), count, first});
    ++count;
  }
}

/// The lines of a text held in memory (see the file comment): returns the lines that carry
/// data, numbering every line. `text` must outlive the scanner.
class LineScanner {
 public:
  explicit LineScanner(std::string_view text) noexcept
      : text_(text), pos_(text.starts_with(kUtf8Bom) ? kUtf8Bom.size() : 0) {}

  /// Next line that is neither blank nor a '#' comment, without its CR/LF; false at the end.
  bool next(std::string_view& out) noexcept {
    while (pos_ < text_.size()) {
      const char* begin = text_.data() + pos_;
      const std::size_t remaining = text_.size() - pos_;
      const auto* newline = static_cast<const char*>(std::memchr(begin, '\n', remaining));
      const std::size_t length =
          newline != nullptr ? static_cast<std::size_t>(newline - begin) : remaining;
      pos_ += length + (newline != nullptr ? 1 : 0);
      ++line_;
      std::string_view line(begin, length);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      // Cheap test first: data rows start with a digit or sign, not with blanks or '#'.
      std::size_t first = 0;
      while (first < line.size() && is_blank(line[first])) ++first;
      if (first == line.size() || line[first] == '#') continue;
      terminated_ = newline != nullptr;
      out = line;
      return true;
    }
    return false;
  }

  /// 1-based number of the line last returned (or of the last line read, at the end).
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  /// Whether the line last returned ended with a newline (false: the text ends inside it).
  [[nodiscard]] bool terminated() const noexcept { return terminated_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
  bool terminated_ = true;
};

/// Appends the shortest decimal text that reads back as exactly `value` (std::to_chars).
void append_double(std::string& out, double value);
void append_int(std::string& out, std::int64_t value);
void append_uint(std::string& out, std::uint64_t value);
/// append_double into a fresh string ("inf", "-inf", "nan" for non-finite values).
[[nodiscard]] std::string format_double(double value);

/// A field quoted for an error message: at most 40 characters (then "..."), non-printable
/// bytes, quotes and backslashes as \xHH, so garbage input cannot garble the terminal.
[[nodiscard]] std::string quote(std::string_view text);

}  // namespace tagnav::io::text
