#pragma once
/// \file
/// The three error tiers of tagnav (docs/architecture.md):
///  1. broken invariants (programmer error) -> TAGNAV_CHECK, throws tagnav::InternalError;
///  2. bad files, configuration, user input -> tagnav::Error carrying file, line and field;
///  3. numerical events -> status values in results (never exceptions).
/// The library never calls exit(); the CLI's main() catches and prints one line.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace tagnav {

/// Where a problem in user input was found. Any part may be empty/zero when unknown.
struct SourceLocation {
  std::string file;      ///< path as given by the user
  std::size_t line = 0;  ///< 1-based line number; 0 = not applicable
  std::string field;     ///< column name, YAML key or option name
};

/// One problem found in user input (a dataset, scenario, config or sample file).
struct Issue {
  SourceLocation where;
  std::string message;  ///< what was wrong and what was expected
  /// "file:line: field: message" (parts omitted when unknown).
  [[nodiscard]] std::string to_string() const;
};

/// Tier 2: bad user input. Carries the first (or only) issue, plus any further issues found
/// when the reader collects all of them (e.g. dataset validation).
class Error : public std::runtime_error {
 public:
  explicit Error(Issue issue);
  Error(std::string file, std::size_t line, std::string field, std::string message);
  explicit Error(std::vector<Issue> issues);  ///< requires !issues.empty()

  [[nodiscard]] const std::vector<Issue>& issues() const noexcept { return issues_; }
  [[nodiscard]] const SourceLocation& where() const noexcept { return issues_.front().where; }

 private:
  std::vector<Issue> issues_;
};

/// Tier 1: a broken invariant inside tagnav. Never caused by user input.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {
[[noreturn]] void check_failed(const char* condition, const char* file, int line,
                               const std::string& message);
}  // namespace detail

}  // namespace tagnav

/// Checks a programmer invariant; on failure throws tagnav::InternalError naming the
/// condition, source position and message. Always on (cheap checks only).
#define TAGNAV_CHECK(cond, msg)                                                    \
  do {                                                                             \
    if (!(cond)) ::tagnav::detail::check_failed(#cond, __FILE__, __LINE__, (msg)); \
  } while (false)
