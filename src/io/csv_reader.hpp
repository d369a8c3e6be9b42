#pragma once
// Internal to tagnav_io: a zero-copy CSV row scanner over a whole file held in memory.
// Format (docs/dataset-format.md): one header row naming the columns (any order), data rows
// with the same number of comma-separated fields, blank lines and lines whose first
// non-blank character is '#' ignored, optional CR before LF, spaces/tabs around fields
// ignored. No quoting: no tagnav field contains a comma. A UTF-8 byte-order mark at the start
// is skipped; a last row without a final newline is refused as truncated (file:line). Lines,
// fields and numbers are those of the library's one reader (tagnav/io/text_fields.hpp).
//
// Speed (docs/performance.md "Dataset parsing"): each row is taken apart in one pass. A field
// that starts like a number is converted by std::from_chars where it stands; when the number
// ends at the comma (or the line end) that is the field, with no search for the comma, no trim
// and no second conversion. Only other fields (blanks, '+', text, bad numbers) are split with
// memchr and left to the caller's strict conversion, which names what is wrong.

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "issue_log.hpp"
#include "tagnav/io/text_fields.hpp"

namespace tagnav::io::detail {

/// A column the reader knows.
struct ColumnSpec {
  std::string_view name;
  bool required = true;
};

class CsvReader {
 public:
  /// Most columns one file may have (header longer than this is an error).
  static constexpr std::size_t kMaxColumns = 64;
  /// Most known columns (slots) per file.
  static constexpr std::size_t kMaxSlots = 16;

  /// Parses the header row; reports an empty file, duplicate or missing required columns
  /// (error) and unknown columns (warning, ignored). `text` must outlive the reader.
  CsvReader(std::string_view text, std::string file, std::span<const ColumnSpec> columns,
            IssueLog& log);

  /// Header found and every required column present; rows can be read.
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  /// Whether column `slot` (index into the spec) is in the header.
  [[nodiscard]] bool has(std::size_t slot) const noexcept { return slot_present_[slot]; }
  [[nodiscard]] std::size_t header_line() const noexcept { return header_line_; }
  [[nodiscard]] const std::string& file() const noexcept { return file_; }

  /// Advances to the next data row with the right field count (others are reported and
  /// skipped). Returns false at the end of the text.
  bool next();
  /// 1-based line number of the current row.
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  /// Trimmed text of column `slot` in the current row (empty when the column is absent).
  [[nodiscard]] std::string_view field(std::size_t slot) const noexcept { return values_[slot]; }
  /// The value of column `slot` when the row pass already read it as a finite number (what
  /// text::parse_double(field(slot)) would give), else nullptr: convert field(slot) then.
  [[nodiscard]] const double* number(std::size_t slot) const noexcept {
    return number_read_[slot] ? &numbers_[slot] : nullptr;
  }
  /// Column name of a slot, for messages.
  [[nodiscard]] std::string_view name(std::size_t slot) const noexcept {
    return columns_[slot].name;
  }
  /// Data rows returned so far.
  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }

 private:
  /// Logs the truncation error for the current (last, newline-less) line.
  void report_truncated();
  /// Takes `line` apart into the slots; returns its field count.
  std::size_t read_fields(std::string_view line) noexcept;

  text::LineScanner lines_;
  std::string file_;
  std::span<const ColumnSpec> columns_;
  IssueLog& log_;
  bool ok_ = false;
  std::size_t line_ = 0;
  std::size_t header_line_ = 0;
  std::size_t header_fields_ = 0;
  std::size_t rows_ = 0;
  std::array<int, kMaxColumns> slot_of_column_{};  // -1 = ignored column
  std::array<bool, kMaxSlots> slot_present_{};
  std::array<std::string_view, kMaxSlots> values_{};
  std::array<double, kMaxSlots> numbers_{};
  std::array<bool, kMaxSlots> number_read_{};
};

/// The header a spec asks for, e.g. "t,ax,ay,az,gx,gy,gz" (required columns only).
[[nodiscard]] std::string expected_header(std::span<const ColumnSpec> columns);

}  // namespace tagnav::io::detail
