// Ranging model files: "key value" lines split and numbers parsed by the library's one reader
// (tagnav/io/text_fields.hpp), doubles printed by its shortest round-trip printer.
#include "model_text.hpp"

#include <cmath>
#include <cstdint>
#include <istream>

#include "tagnav/core/error.hpp"
#include "tagnav/io/text_fields.hpp"

namespace tagnav::ranging::detail {

namespace text = io::text;

std::string format_double(double value) { return text::format_double(value); }

ModelReader::ModelReader(std::istream& in, std::string source)
    : in_(in), source_(std::move(source)) {}

void ModelReader::fail(const std::string& field, const std::string& message) const {
  throw Error(source_, line_, field, message);
}

std::vector<std::string> ModelReader::next(const std::string& field) {
  std::string line;
  while (std::getline(in_, line)) {
    ++line_;
    std::vector<std::string> parts;
    text::split_blanks(line, [&](const text::Field& token) { parts.emplace_back(token.text); });
    if (parts.empty() || parts.front().front() == '#') continue;
    return parts;
  }
  ++line_;
  fail(field, "unexpected end of file, expected '" + field + "'");
}

std::string ModelReader::value(const std::string& key) {
  const auto parts = next(key);
  if (parts.front() != key) fail(key, "expected key '" + key + "', found '" + parts.front() + "'");
  if (parts.size() != 2) fail(key, "expected exactly one value after '" + key + "'");
  return parts[1];
}

double ModelReader::parse_number_or_inf(const std::string& token, const std::string& field) const {
  double value = 0.0;
  const text::NumberStatus status = text::parse_double(token, value);
  // inf is the open upper edge of the last sigma bin (docs/methods/ranging.md); NaN is never a
  // number here.
  const bool infinite = status == text::NumberStatus::kNonFinite && std::isinf(value);
  if (status != text::NumberStatus::kOk && !infinite) {
    fail(field, "expected a number, found '" + token + "'");
  }
  return value;
}

double ModelReader::parse_number(const std::string& token, const std::string& field) const {
  const double value = parse_number_or_inf(token, field);
  if (!std::isfinite(value)) fail(field, "expected a finite number, found '" + token + "'");
  return value;
}

double ModelReader::number(const std::string& key) { return parse_number(value(key), key); }

std::size_t ModelReader::count(const std::string& key, std::size_t max_count) {
  const std::string token = value(key);
  std::uint64_t n = 0;
  if (text::parse_uint(token, n) != text::NumberStatus::kOk || n > max_count) {
    fail(key, "expected a count in 0.." + std::to_string(max_count) + ", found '" + token + "'");
  }
  return static_cast<std::size_t>(n);
}

void ModelReader::finish() {
  const auto parts = next("end");
  if (parts.size() != 1 || parts.front() != "end") {
    fail("end", "expected 'end', found '" + parts.front() + "'");
  }
  std::string line;
  while (std::getline(in_, line)) {
    ++line_;
    const auto first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos && line[first] != '#')
      fail("end", "unexpected text after 'end'");
  }
}

}  // namespace tagnav::ranging::detail
