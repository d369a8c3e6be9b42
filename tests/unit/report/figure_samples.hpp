#pragma once
// Builders shared by the figure/table tests of tagnav_report.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tagnav/report/figure.hpp"

namespace tagnav::report::testing_samples {

inline Series make_series(std::string name, std::vector<double> x, std::vector<double> y,
                          std::vector<double> y_low = {}, std::vector<double> y_high = {}) {
  Series series;
  series.name = std::move(name);
  series.x = std::move(x);
  series.y = std::move(y);
  series.y_low = std::move(y_low);
  series.y_high = std::move(y_high);
  return series;
}

/// A fresh empty directory under the system temp dir, unique per test.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tagnav_figure_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

}  // namespace tagnav::report::testing_samples
