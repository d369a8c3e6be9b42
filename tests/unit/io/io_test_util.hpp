#pragma once
// Shared helpers of the io unit tests: scratch directories, file text, a complete example
// dataset and issue matchers that print the whole report on failure.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "tagnav/io/dataset.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav {
/// gtest printer: issues as "file:line: field: message" instead of raw bytes.
inline void PrintTo(const Issue& issue, std::ostream* os) { *os << issue.to_string(); }
}  // namespace tagnav

namespace tagnav::io::test {

// `count` IMU rows at 100 Hz with full-precision values (~110 bytes each in imu.csv).
inline std::vector<ImuRecord> imu_rows(int count) {
  std::vector<ImuRecord> rows;
  for (int i = 0; i < count; ++i) {
    const double t = 0.01 * i + 1.0 / 3.0;
    rows.push_back({t, Eigen::Vector3d(std::sin(t) / 3.0, -0.2, 9.81 + t / 7.0),
                    Eigen::Vector3d(1e-5 * i, 0.0, std::cos(t) / 9.0)});
  }
  return rows;
}

/// A fresh directory under the system temp dir named after the running test; removed on
/// destruction.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("tagnav_io_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  [[nodiscard]] std::string str() const { return path_.string(); }
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

/// Replaces the 1-based line `line` of a file with `text`.
inline void replace_line(const std::string& path, std::size_t line, const std::string& text) {
  std::istringstream in(read_text(path));
  std::string out, current;
  for (std::size_t n = 1; std::getline(in, current); ++n)
    out += (n == line ? text : current) + "\n";
  write_text(path, out);
}

/// Appends a line to a file.
inline void append_line(const std::string& path, const std::string& text) {
  write_text(path, read_text(path) + text + "\n");
}

/// Every issue of a list, one per line, for failure messages.
inline std::string dump(const std::vector<Issue>& issues) {
  std::string text;
  for (const auto& issue : issues) text += "  " + issue.to_string() + "\n";
  return text.empty() ? "  (none)\n" : text;
}

inline std::string dump(const ValidationReport& report) {
  return "errors:\n" + dump(report.errors) + "warnings:\n" + dump(report.warnings);
}

/// Matches an Issue whose file ends with `file`, at `line` (0 = any), with `field` (empty =
/// any) and a message containing `text`.
MATCHER_P4(IssueAt, file, line, field, text, "") {
  const Issue& issue = arg;
  const std::string f = issue.where.file;
  const std::string want_file = file;
  const bool file_ok = f.size() >= want_file.size() &&
                       f.compare(f.size() - want_file.size(), want_file.size(), want_file) == 0;
  const bool line_ok =
      static_cast<std::size_t>(line) == 0 || issue.where.line == static_cast<std::size_t>(line);
  const bool field_ok = std::string(field).empty() || issue.where.field == std::string(field);
  const bool text_ok = issue.message.find(text) != std::string::npos;
  *result_listener << issue.to_string();
  return file_ok && line_ok && field_ok && text_ok;
}

/// A small but complete dataset: 2 antennas, 3 tags, every sensor, ground truth, a road.
/// Values chosen so that doubles need all 17 digits (1/3, 0.1 sums) to survive a round trip.
/// Format version 1 content only (the version-2 sensors: dataset_v2_test.cpp), so its
/// format_version is 1, as write -> read gives back.
inline Dataset example_dataset() {
  Dataset d;
  d.meta.format_version = 1;
  d.meta.origin = GeodeticOrigin{35.681236, 139.767125, 40.0};
  d.meta.rssi_unit = RssiUnit::kDbm;
  d.meta.rssi_min = -110.0;
  d.meta.rssi_max = -20.0;
  d.meta.antennas = {Eigen::Vector3d(1.5, 0.8, 1.2), Eigen::Vector3d(-1.5, -0.8, 1.2)};
  d.meta.imu_lever_arm = Eigen::Vector3d(0.1, 0.0, 0.3);
  d.meta.imu = {true, 100.0, 0.1};
  d.meta.wheel = {true, 100.0, 0.05};
  d.meta.compass = {true, 10.0, 0.01};
  d.meta.rfid = {true, 1.0 / 3.0, 2.0};
  geo::RoadSpec road;
  road.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 0, 1.0 / 3.0),
                     Eigen::Vector3d(200, 50, 1)};
  road.lane_widths_m = {3.5, 3.5};
  road.height_m = 5.0;
  d.meta.road = road;
  d.meta.provenance = "unit test \"example\"\nseed: 42";

  std::vector<site::Tag> tags(3);
  tags[0].id = 7;
  tags[0].position_enu = Eigen::Vector3d(10.0, 3.5, 0.0);
  tags[0].r1 = -70.0;
  tags[0].tx_interval_s = 3.0;
  tags[0].boundary = 2;
  tags[1].id = 8;
  tags[1].position_enu = Eigen::Vector3d(20.1, -3.5, 0.1 + 0.2);
  tags[2].id = 123456789012ULL;
  tags[2].position_enu = Eigen::Vector3d(-1e-300, 1.0 / 3.0, -0.0);
  tags[2].boundary = 0;
  d.tags = site::TagDatabase(tags);

  for (int i = 0; i < 20; ++i) {
    const double t = 0.01 * i;
    d.imu.push_back({t, Eigen::Vector3d(0.1 * i, -0.2, 9.80665), Eigen::Vector3d(0, 0, 0.01 * i)});
    d.wheel.push_back({t + 0.005, 10.0 + 1.0 / 3.0});
  }
  for (int i = 0; i < 3; ++i) d.compass.push_back({0.1 * i, 0.5 - 0.1 * i});
  d.rfid.push_back({0.05, 0, 7, -60.5});
  d.rfid.push_back({0.05, 1, 7, -61.25});
  d.rfid.push_back({0.12, 0, 8, -80.0});
  d.rfid.push_back({0.15, 1, 123456789012ULL, -99.875});
  for (int i = 0; i < 5; ++i) {
    d.groundtruth.push_back(
        {0.05 * i, Eigen::Vector3d(0.5 * i, 1.75, 0.0), 0.0, 10.0, i < 3 ? 0 : 1});
  }
  return d;
}

// The example dataset of the v1 tests plus every version-2 sensor, with each optional field
// both given and absent.
inline Dataset example_v2_dataset() {
  Dataset d = example_dataset();
  d.meta.format_version = 2;
  d.meta.ranges = {true, 10.0, 0.1};
  d.meta.gnss = {true, 1.0, 1.5};
  d.meta.odometry = {true, 50.0, 0.05};
  d.ranges = {{0.05, 0, 7, 4.25, 0.1},
              {0.05, 0, 8, 1.0 / 3.0, 0.0},  // sigma not stated
              {0.15, 1, 123456789012ULL, 0.0, 0.25}};
  GnssRecord three_d{0.0, Eigen::Vector3d(0.1, 1.8, 0.3), 1.5, 3.0, 13.9, 0.0012};
  GnssRecord two_d{0.1, Eigen::Vector3d(1.4, 1.7, 0.0), 2.5, 0.0, 13.8, std::nullopt};
  GnssRecord bare{0.2, Eigen::Vector3d(2.8, 1.75, -0.5), 0.02, 0.04, std::nullopt, std::nullopt};
  d.gnss = {three_d, two_d, bare};
  for (int i = 0; i < 4; ++i) d.odometry.push_back({0.02 * i, 10.0 + 0.1 * i, -0.01 * i});
  return d;
}

/// Fixture: a valid dataset (example_dataset() unless the derived fixture passes another)
/// written to a fresh ScratchDir and checked valid before the test, with its files' paths
/// and its validation at hand.
class DatasetOnDisk : public ::testing::Test {
 protected:
  DatasetOnDisk() : DatasetOnDisk(example_dataset()) {}
  explicit DatasetOnDisk(Dataset dataset) : dataset_(std::move(dataset)) {}
  void SetUp() override {
    write_dataset(dataset_, dir_.str());
    const ValidationReport clean = validate_dataset(dir_.str());
    ASSERT_TRUE(clean.ok()) << dump(clean);
  }
  [[nodiscard]] std::string file(const std::string& name) const { return dir_.file(name); }
  [[nodiscard]] ValidationReport validate() const { return validate_dataset(dir_.str()); }
  void append_line_to(const std::string& name, const std::string& text) const {
    append_line(file(name), text);
  }

  Dataset dataset_;
  ScratchDir dir_;
};

}  // namespace tagnav::io::test
