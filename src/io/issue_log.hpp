#pragma once
// Internal to tagnav_io: collects validation issues with a cap per file, so a broken 100 MB
// file yields a readable report ("... N more") instead of millions of lines.

#include <cstddef>
#include <map>
#include <string>
#include <string_view>

#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io::detail {

class IssueLog {
 public:
  /// cap_per_file >= 1: issues kept per file and severity; the rest are only counted.
  explicit IssueLog(std::size_t cap_per_file = kMaxIssuesPerFile);

  void error(const std::string& file, std::size_t line, std::string_view field,
             std::string message);
  void warning(const std::string& file, std::size_t line, std::string_view field,
               std::string message);

  [[nodiscard]] std::size_t error_count() const noexcept { return error_count_; }
  /// Nothing logged (no error, no warning).
  [[nodiscard]] bool empty() const noexcept { return per_file_.empty(); }
  /// Errors logged for one file (kept or not).
  [[nodiscard]] std::size_t error_count(const std::string& file) const;

  /// Appends what `other` logged, as if it had been logged here after everything so far: the
  /// per-file cap applies to the sum (so a file parsed on another thread into its own log
  /// reads the same as one parsed here). `other` is left empty.
  void append(IssueLog&& other);

  /// Moves everything into `report`, one "... N more" issue per file that hit the cap.
  void finish(ValidationReport& report);

 private:
  struct PerFile {
    std::size_t errors = 0;
    std::size_t warnings = 0;
  };
  std::size_t cap_;
  std::size_t error_count_ = 0;
  ValidationReport report_;
  std::map<std::string, PerFile> per_file_;  // ordered: deterministic "more" lines
};

}  // namespace tagnav::io::detail
