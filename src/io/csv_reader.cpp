#include "csv_reader.hpp"

#include <cstring>
#include <utility>

#include "tagnav/core/error.hpp"
#include "text_format.hpp"

namespace tagnav::io::detail {

std::string expected_header(std::span<const ColumnSpec> columns) {
  std::string text;
  for (const auto& column : columns) {
    if (!column.required) continue;
    if (!text.empty()) text += ',';
    text += column.name;
  }
  return text;
}

CsvReader::CsvReader(std::string_view text, std::string file, std::span<const ColumnSpec> columns,
                     IssueLog& log)
    : lines_(text), file_(std::move(file)), columns_(columns), log_(log) {
  TAGNAV_CHECK(columns.size() <= kMaxSlots, "too many columns in a CSV spec");
  slot_of_column_.fill(-1);
  // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first column's name:
  // the line scanner skips it.
  std::string_view header;
  if (!lines_.next(header)) {
    log_.error(file_, 0, "",
               "empty file (expected a header row '" + expected_header(columns) + "')");
    return;
  }
  line_ = lines_.line();
  if (!lines_.terminated()) report_truncated();
  header_line_ = line_;
  bool header_ok = true;
  header_fields_ = text::split(header, ',', [&](const text::Field& field) {
    const std::string_view name = field.text;
    if (field.index >= kMaxColumns) return;
    for (std::size_t slot = 0; slot < columns_.size(); ++slot) {
      if (columns_[slot].name != name) continue;
      if (slot_present_[slot]) {
        log_.error(file_, line_, name, "duplicate column in header");
        header_ok = false;
      } else {
        slot_present_[slot] = true;
        slot_of_column_[field.index] = static_cast<int>(slot);
      }
      return;
    }
    log_.warning(
        file_, line_, name.empty() ? std::string_view("header") : name,
        "unknown column " + quote(name) + " ignored (known: " +
            [&] {
              std::string known;
              for (const auto& column : columns_) {
                if (!known.empty()) known += ',';
                known += column.name;
              }
              return known;
            }() +
            ")");
  });
  if (header_fields_ > kMaxColumns) {
    log_.error(file_, line_, "header",
               "too many columns (" + std::to_string(header_fields_) + ", at most " +
                   std::to_string(kMaxColumns) + ")");
    return;
  }
  for (std::size_t slot = 0; slot < columns_.size(); ++slot) {
    if (columns_[slot].required && !slot_present_[slot]) {
      log_.error(file_, line_, columns_[slot].name,
                 "missing column (expected header '" + expected_header(columns) + "')");
      header_ok = false;
    }
  }
  ok_ = header_ok;
}

void CsvReader::report_truncated() {
  // Every writer ends a row with a newline; a last line without one is where a copy or a
  // download stopped, possibly inside its last field ("12.345" cut to "12.3" still parses),
  // so the row is refused rather than read short.
  log_.error(file_, line_, "",
             "no newline at the end of the last line: the file looks truncated (a row may be "
             "cut inside a field); end the file with a newline if it is complete");
}

std::size_t CsvReader::read_fields(std::string_view line) noexcept {
  const char* begin = line.data();
  const char* const end = begin + line.size();
  std::size_t count = 0;
  while (true) {
    double value = 0.0;
    const char* field_end = text::scan_double(begin, end, ',', value);
    const bool is_number = field_end != nullptr;
    std::string_view field;
    if (is_number) {
      field = std::string_view(begin, static_cast<std::size_t>(field_end - begin));
    } else {
      const auto* comma =
          static_cast<const char*>(std::memchr(begin, ',', static_cast<std::size_t>(end - begin)));
      field_end = comma != nullptr ? comma : end;
      field = trim(std::string_view(begin, static_cast<std::size_t>(field_end - begin)));
    }
    if (count < header_fields_) {
      const int slot = slot_of_column_[count];
      if (slot >= 0) {
        const auto s = static_cast<std::size_t>(slot);
        values_[s] = field;
        numbers_[s] = value;
        number_read_[s] = is_number;
      }
    }
    ++count;
    if (field_end == end) return count;
    begin = field_end + 1;
  }
}

bool CsvReader::next() {
  if (!ok_) return false;
  std::string_view line;
  while (lines_.next(line)) {
    line_ = lines_.line();
    const bool unterminated = !lines_.terminated();
    const std::size_t count = read_fields(line);
    if (count != header_fields_) {
      log_.error(file_, line_, "",
                 "expected " + std::to_string(header_fields_) +
                     " fields (as in the header on line " + std::to_string(header_line_) +
                     "), found " + std::to_string(count));
      if (unterminated) report_truncated();
      continue;
    }
    if (unterminated) {
      report_truncated();
      return false;
    }
    ++rows_;
    return true;
  }
  line_ = lines_.line();
  return false;
}

}  // namespace tagnav::io::detail
