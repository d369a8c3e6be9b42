#include "model_text.hpp"

#include <charconv>
#include <cmath>
#include <istream>
#include <sstream>
#include <system_error>

#include "tagnav/core/error.hpp"

namespace tagnav::ranging::detail {

std::string format_double(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  TAGNAV_CHECK(result.ec == std::errc(), "to_chars failed");
  return std::string(buffer, result.ptr);
}

ModelReader::ModelReader(std::istream& in, std::string source)
    : in_(in), source_(std::move(source)) {}

void ModelReader::fail(const std::string& field, const std::string& message) const {
  throw Error(source_, line_, field, message);
}

std::vector<std::string> ModelReader::next(const std::string& field) {
  std::string text;
  while (std::getline(in_, text)) {
    ++line_;
    std::istringstream tokens(text);
    std::vector<std::string> parts;
    std::string token;
    while (tokens >> token) parts.push_back(token);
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
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec != std::errc() || result.ptr != end || std::isnan(value)) {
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
  std::size_t n = 0;
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, n);
  if (result.ec != std::errc() || result.ptr != end || n > max_count) {
    fail(key, "expected a count in 0.." + std::to_string(max_count) + ", found '" + token + "'");
  }
  return n;
}

void ModelReader::finish() {
  const auto parts = next("end");
  if (parts.size() != 1 || parts.front() != "end") {
    fail("end", "expected 'end', found '" + parts.front() + "'");
  }
  std::string text;
  while (std::getline(in_, text)) {
    ++line_;
    const auto first = text.find_first_not_of(" \t\r");
    if (first != std::string::npos && text[first] != '#')
      fail("end", "unexpected text after 'end'");
  }
}

}  // namespace tagnav::ranging::detail
