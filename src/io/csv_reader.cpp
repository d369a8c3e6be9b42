#include "csv_reader.hpp"

#include <cstring>
#include <utility>

#include "tagnav/core/error.hpp"
#include "text_format.hpp"

namespace tagnav::io::detail {

namespace {
// Splits `line` at commas, calling on_field(index, trimmed field); returns the field count.
template <class OnField>
std::size_t split(std::string_view line, OnField&& on_field) {
  std::size_t count = 0;
  const char* begin = line.data();
  const char* const end = begin + line.size();
  while (true) {
    const auto* comma =
        static_cast<const char*>(std::memchr(begin, ',', static_cast<std::size_t>(end - begin)));
    const char* field_end = comma != nullptr ? comma : end;
    on_field(count, trim(std::string_view(begin, static_cast<std::size_t>(field_end - begin))));
    ++count;
    if (comma == nullptr) return count;
    begin = comma + 1;
  }
}
}  // namespace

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
    : text_(text), file_(std::move(file)), columns_(columns), log_(log) {
  TAGNAV_CHECK(columns.size() <= kMaxSlots, "too many columns in a CSV spec");
  slot_of_column_.fill(-1);
  // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first column's name.
  if (text_.starts_with(kUtf8Bom)) pos_ = kUtf8Bom.size();
  std::string_view header;
  if (!next_line(header)) {
    log_.error(file_, 0, "",
               "empty file (expected a header row '" + expected_header(columns) + "')");
    return;
  }
  if (unterminated_) report_truncated();
  header_line_ = line_;
  bool header_ok = true;
  header_fields_ = split(header, [&](std::size_t index, std::string_view name) {
    if (index >= kMaxColumns) return;
    for (std::size_t slot = 0; slot < columns_.size(); ++slot) {
      if (columns_[slot].name != name) continue;
      if (slot_present_[slot]) {
        log_.error(file_, line_, name, "duplicate column in header");
        header_ok = false;
      } else {
        slot_present_[slot] = true;
        slot_of_column_[index] = static_cast<int>(slot);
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

bool CsvReader::next_line(std::string_view& out) {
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
    while (first < line.size() && (line[first] == ' ' || line[first] == '\t')) ++first;
    if (first == line.size() || line[first] == '#') continue;
    unterminated_ = newline == nullptr;
    out = line;
    return true;
  }
  return false;
}

bool CsvReader::next() {
  if (!ok_) return false;
  std::string_view line;
  while (next_line(line)) {
    const std::size_t count = split(line, [this](std::size_t index, std::string_view value) {
      if (index < header_fields_) {
        const int slot = slot_of_column_[index];
        if (slot >= 0) values_[static_cast<std::size_t>(slot)] = value;
      }
    });
    if (count != header_fields_) {
      log_.error(file_, line_, "",
                 "expected " + std::to_string(header_fields_) +
                     " fields (as in the header on line " + std::to_string(header_line_) +
                     "), found " + std::to_string(count));
      if (unterminated_) report_truncated();
      continue;
    }
    if (unterminated_) {
      report_truncated();
      return false;
    }
    ++rows_;
    return true;
  }
  return false;
}

}  // namespace tagnav::io::detail
