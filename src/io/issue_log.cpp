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

void IssueLog::append(IssueLog&& other) {
  // other kept the first min(count, cap) issues of each file in order; of those, this log
  // keeps as many as its own cap still allows, and counts the rest.
  std::map<std::string, PerFile> kept_from_other;
  const auto take = [&](std::vector<Issue>& from, std::vector<Issue>& to,
                        std::size_t PerFile::*counter) {
    for (auto& issue : from) {
      ++(kept_from_other[issue.where.file].*counter);
      auto& count = per_file_[issue.where.file].*counter;
      if (count++ < cap_) to.push_back(std::move(issue));
    }
  };
  take(other.report_.errors, report_.errors, &PerFile::errors);
  take(other.report_.warnings, report_.warnings, &PerFile::warnings);
  for (const auto& [file, counts] : other.per_file_) {
    const PerFile& kept = kept_from_other[file];
    per_file_[file].errors += counts.errors - kept.errors;  // logged there beyond its cap
    per_file_[file].warnings += counts.warnings - kept.warnings;
  }
  error_count_ += other.error_count_;
  other.report_ = ValidationReport{};
  other.per_file_.clear();
  other.error_count_ = 0;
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
