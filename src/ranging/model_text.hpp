#pragma once
// Internal helpers for the ranging model text format (docs/methods/ranging.md §Model file):
// "key value" lines, doubles written with shortest round-trip precision (std::to_chars) so a
// save/load cycle reproduces every parameter bit for bit.

#include <cstddef>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace tagnav::ranging::detail {

/// Shortest decimal text that parses back to exactly `value` ("inf"/"-inf"/"nan" too).
std::string format_double(double value);

/// Reads a model file line by line, skipping blank lines and `#` comments, and throws
/// tagnav::Error(source, line, field, ...) on anything unexpected.
class ModelReader {
 public:
  ModelReader(std::istream& in, std::string source);

  /// Next non-blank line split on whitespace; throws at end of input (`field` names what
  /// was expected there).
  std::vector<std::string> next(const std::string& field);
  /// Expects "key value" and returns value.
  std::string value(const std::string& key);
  double number(const std::string& key);  ///< finite double
  std::size_t count(const std::string& key, std::size_t max_count);
  /// Parses a finite double token found on the current line for `field`.
  double parse_number(const std::string& token, const std::string& field) const;
  /// Parses a double token that may be +inf.
  double parse_number_or_inf(const std::string& token, const std::string& field) const;
  /// Expects the final "end" line and nothing but blanks/comments after it.
  void finish();

  [[noreturn]] void fail(const std::string& field, const std::string& message) const;
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

 private:
  std::istream& in_;
  std::string source_;
  std::size_t line_ = 0;
};

}  // namespace tagnav::ranging::detail
