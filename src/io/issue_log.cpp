#include "issue_log.hpp"

#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::io::detail {

IssueLog::IssueLog(std::size_t cap_per_file) : cap_(cap_per_file) {
  TAGNAV_CHECK(cap_per_file >= 1, "issue cap must be at least 1");
}

void IssueLog::error(const std::string& file, std::size_t line, std::string_view field,
                     std::string message) {
  ++error_count_;
  auto& count = per_file_[file].errors;
  if (count++ < cap_) {
    report_.errors.push_back(Issue{{file, line, std::string(field)}, std::move(message)});
  }
}

void IssueLog::warning(const std::string& file, std::size_t line, std::string_view field,
                       std::string message) {
  auto& count = per_file_[file].warnings;
  if (count++ < cap_) {
    report_.warnings.push_back(Issue{{file, line, std::string(field)}, std::move(message)});
  }
}

std::size_t IssueLog::error_count(const std::string& file) const {
  const auto it = per_file_.find(file);
  return it == per_file_.end() ? 0 : it->second.errors;
}

void IssueLog::finish(ValidationReport& report) {
  for (const auto& [file, counts] : per_file_) {
    if (counts.errors > cap_) {
      report_.errors.push_back(Issue{
          {file, 0, ""},
          "... " + std::to_string(counts.errors - cap_) + " more errors in this file not shown"});
    }
    if (counts.warnings > cap_) {
      report_.warnings.push_back(Issue{{file, 0, ""},
                                       "... " + std::to_string(counts.warnings - cap_) +
                                           " more warnings in this file not shown"});
    }
  }
  for (auto& issue : report_.errors) report.errors.push_back(std::move(issue));
  for (auto& issue : report_.warnings) report.warnings.push_back(std::move(issue));
  report_ = ValidationReport{};
  per_file_.clear();
  error_count_ = 0;
}

}  // namespace tagnav::io::detail
