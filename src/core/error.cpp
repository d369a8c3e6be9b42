#include "tagnav/core/error.hpp"

#include <sstream>
#include <utility>

namespace tagnav {

std::string Issue::to_string() const {
  std::ostringstream out;
  if (!where.file.empty()) {
    out << where.file;
    if (where.line > 0) out << ':' << where.line;
    out << ": ";
  }
  if (!where.field.empty()) out << where.field << ": ";
  out << message;
  return out.str();
}

namespace {
std::string summarise(const std::vector<Issue>& issues) {
  if (issues.empty()) return "unknown error";
  std::string text = issues.front().to_string();
  if (issues.size() > 1) text += " (and " + std::to_string(issues.size() - 1) + " more)";
  return text;
}
}  // namespace

Error::Error(Issue issue) : Error(std::vector<Issue>{std::move(issue)}) {}

Error::Error(std::string file, std::size_t line, std::string field, std::string message)
    : Error(Issue{{std::move(file), line, std::move(field)}, std::move(message)}) {}

Error::Error(std::vector<Issue> issues)
    : std::runtime_error(summarise(issues)), issues_(std::move(issues)) {
  if (issues_.empty()) issues_.push_back(Issue{{}, "unknown error"});
}

namespace detail {
void check_failed(const char* condition, const char* file, int line, const std::string& message) {
  std::ostringstream out;
  out << "tagnav internal check failed: " << condition << " at " << file << ':' << line << ": "
      << message;
  throw InternalError(out.str());
}
}  // namespace detail

}  // namespace tagnav
