#pragma once
// Internal to the sim module: strict reading of YAML mappings for scenario files. Every key
// read is remembered (unknown keys are errors) with its line, so that errors found later
// (option validation) can still point at the YAML line.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tagnav/core/error.hpp"

namespace tagnav::sim::detail {

/// The file being read and the line of every field read so far (full dotted path).
struct YamlContext {
  std::string file;
  std::map<std::string, std::size_t> lines;
  /// Line of a field path, or of its closest recorded parent; 0 when unknown.
  [[nodiscard]] std::size_t line_of(std::string path) const {
    for (;;) {
      const auto it = lines.find(path);
      if (it != lines.end()) return it->second;
      const auto dot = path.find_last_of(".[");
      if (dot == std::string::npos) return 0;
      path.resize(dot);
    }
  }
};

inline std::size_t line_of(const YAML::Node& node) {
  if (!node.IsDefined()) return 0;
  const auto mark = node.Mark();
  return mark.line >= 0 ? static_cast<std::size_t>(mark.line) + 1 : 0;
}

/// A YAML mapping read strictly.
class MapReader {
 public:
  // An absent or empty section reads as an empty mapping: every key takes its default.
  // (yaml-cpp: only IsDefined() may be asked of a missing node, and Node::operator= assigns
  // contents, so the choice is made in the initialiser.)
  MapReader(const YAML::Node& node, std::shared_ptr<YamlContext> context, std::string path)
      : node_(node.IsDefined() && !node.IsNull() ? node : YAML::Node(YAML::NodeType::Null)),
        context_(std::move(context)),
        path_(std::move(path)) {
    if (!node_.IsNull() && !node_.IsMap())
      fail_at(node, path_, "expected a mapping of keys to values");
  }

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] const std::shared_ptr<YamlContext>& context() const noexcept { return context_; }
  [[nodiscard]] std::string field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  [[nodiscard]] bool has(const std::string& key) const {
    const YAML::Node& map = node_;
    return map.IsMap() && map[key].IsDefined();
  }

  /// The node of a key (marks it as used); undefined node when absent.
  YAML::Node node(const std::string& key) {
    used_.insert(key);
    if (!node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& map = node_;
    YAML::Node child = map[key];
    if (child.IsDefined()) context_->lines[field(key)] = line_of(child);
    return child;
  }

  double number(const std::string& key, double fallback) {
    const YAML::Node n = node(key);
    return n.IsDefined() ? to_number(n, field(key)) : fallback;
  }
  double number(const std::string& key) {
    require(key);
    return number(key, 0.0);
  }
  /// A number that may also be written `inf` / `.inf`.
  double number_or_inf(const std::string& key, double fallback) {
    const YAML::Node n = node(key);
    if (!n.IsDefined()) return fallback;
    if (n.IsScalar() && (n.Scalar() == "inf" || n.Scalar() == ".inf" || n.Scalar() == "infinity")) {
      return std::numeric_limits<double>::infinity();
    }
    return to_number(n, field(key));
  }
  long long integer(const std::string& key, long long fallback) {
    const YAML::Node n = node(key);
    if (!n.IsDefined()) return fallback;
    const double value = to_number(n, field(key));
    if (value != std::floor(value) || std::abs(value) > 9.0e15) {
      fail_at(n, field(key), "expected an integer, got '" + n.Scalar() + "'");
    }
    return static_cast<long long>(value);
  }
  bool boolean(const std::string& key, bool fallback) {
    const YAML::Node n = node(key);
    if (!n.IsDefined()) return fallback;
    bool value = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, value)) {
      fail_at(n, field(key), "expected true or false");
    }
    return value;
  }
  std::string text(const std::string& key, const std::string& fallback) {
    const YAML::Node n = node(key);
    if (!n.IsDefined()) return fallback;
    if (!n.IsScalar()) fail_at(n, field(key), "expected a text value");
    return n.Scalar();
  }
  std::string text(const std::string& key) {
    require(key);
    return text(key, "");
  }
  /// A list of numbers (e.g. [x, y, z]); `size` 0 = any length >= 1.
  std::vector<double> numbers(const std::string& key, std::size_t size = 0) {
    const YAML::Node n = node(key);
    return to_numbers(n, field(key), size);
  }
  MapReader map(const std::string& key) { return MapReader(node(key), context_, field(key)); }

  void require(const std::string& key) {
    if (!has(key))
      fail_at(node_, path_.empty() ? key : path_, "missing required key '" + key + "'");
  }

  /// Throws on the first key that was never read.
  void finish() const {
    if (!node_.IsMap()) return;
    for (const auto& entry : node_) {
      const std::string key = entry.first.Scalar();
      if (used_.count(key) == 0) {
        std::string known;
        for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
        fail_at(entry.first, field(key), "unknown key '" + key + "' (known here: " + known + ")");
      }
    }
  }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    const std::string f = field(key);
    throw Error(context_->file, context_->line_of(f) != 0 ? context_->line_of(f) : line_of(node_),
                f, message);
  }
  [[noreturn]] void fail_at(const YAML::Node& at, const std::string& f,
                            const std::string& message) const {
    std::size_t line = line_of(at);
    if (line == 0) line = context_->line_of(f);
    if (line == 0) line = line_of(node_);
    throw Error(context_->file, line, f, message);
  }

  double to_number(const YAML::Node& n, const std::string& f) const {
    double value = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, value) || !std::isfinite(value)) {
      fail_at(n, f,
              "expected a finite number, got " +
                  (n.IsScalar() ? "'" + n.Scalar() + "'" : std::string("a collection")));
    }
    return value;
  }
  std::vector<double> to_numbers(const YAML::Node& n, const std::string& f,
                                 std::size_t size) const {
    if (!n.IsDefined() || !n.IsSequence() || n.size() == 0)
      fail_at(n, f, "expected a list of numbers");
    if (size != 0 && n.size() != size) {
      fail_at(n, f,
              "expected a list of " + std::to_string(size) + " numbers, got " +
                  std::to_string(n.size()));
    }
    std::vector<double> values;
    for (std::size_t i = 0; i < n.size(); ++i)
      values.push_back(to_number(n[i], f + "[" + std::to_string(i) + "]"));
    return values;
  }

 private:
  YAML::Node node_;
  std::shared_ptr<YamlContext> context_;
  std::string path_;
  std::set<std::string> used_;
};

}  // namespace tagnav::sim::detail
