// write_dataset -> read_dataset gives back exactly the same Dataset, the writer is
// byte-deterministic, and optional files may be absent.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_summary.hpp"

namespace tagnav::io {
namespace {

using test::example_dataset;
using test::imu_rows;
using test::read_text;
using test::ScratchDir;
using ::testing::IsEmpty;

// Bitwise double equality: the writer promises exact round trips (shortest repr), and
// -0.0 must stay -0.0, so not even a 1-ulp tolerance is allowed.
bool same_double(double a, double b) {
  return std::signbit(a) == std::signbit(b) && (a == b || (std::isnan(a) && std::isnan(b)));
}
bool same_vector(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return same_double(a.x(), b.x()) && same_double(a.y(), b.y()) && same_double(a.z(), b.z());
}

void expect_same(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.meta.format_version, b.meta.format_version);
  ASSERT_EQ(a.meta.origin.has_value(), b.meta.origin.has_value());
  if (a.meta.origin) {
    EXPECT_TRUE(same_double(a.meta.origin->latitude_deg, b.meta.origin->latitude_deg));
    EXPECT_TRUE(same_double(a.meta.origin->longitude_deg, b.meta.origin->longitude_deg));
    EXPECT_TRUE(same_double(a.meta.origin->height_m, b.meta.origin->height_m));
  }
  EXPECT_EQ(a.meta.rssi_unit, b.meta.rssi_unit);
  EXPECT_TRUE(same_double(a.meta.rssi_min, b.meta.rssi_min));
  EXPECT_TRUE(same_double(a.meta.rssi_max, b.meta.rssi_max));
  ASSERT_EQ(a.meta.antennas.size(), b.meta.antennas.size());
  for (std::size_t i = 0; i < a.meta.antennas.size(); ++i) {
    EXPECT_TRUE(same_vector(a.meta.antennas[i], b.meta.antennas[i])) << "antenna " << i;
  }
  EXPECT_TRUE(same_vector(a.meta.imu_lever_arm, b.meta.imu_lever_arm));
  const std::array<std::pair<const SensorInfo*, const SensorInfo*>, 4> infos{
      {{&a.meta.imu, &b.meta.imu},
       {&a.meta.wheel, &b.meta.wheel},
       {&a.meta.compass, &b.meta.compass},
       {&a.meta.rfid, &b.meta.rfid}}};
  for (const auto& [x, y] : infos) {
    EXPECT_EQ(x->present, y->present);
    EXPECT_TRUE(same_double(x->rate_hz, y->rate_hz));
    EXPECT_TRUE(same_double(x->noise_sigma, y->noise_sigma));
  }
  ASSERT_EQ(a.meta.road.has_value(), b.meta.road.has_value());
  if (a.meta.road) {
    ASSERT_EQ(a.meta.road->centreline.size(), b.meta.road->centreline.size());
    for (std::size_t i = 0; i < a.meta.road->centreline.size(); ++i) {
      EXPECT_TRUE(same_vector(a.meta.road->centreline[i], b.meta.road->centreline[i]));
    }
    EXPECT_EQ(a.meta.road->lane_widths_m, b.meta.road->lane_widths_m);
    EXPECT_TRUE(same_double(a.meta.road->height_m, b.meta.road->height_m));
  }
  EXPECT_EQ(a.meta.provenance, b.meta.provenance);

  ASSERT_EQ(a.tags.size(), b.tags.size());
  for (std::size_t i = 0; i < a.tags.size(); ++i) {
    const auto& x = a.tags.tags()[i];
    const auto& y = b.tags.tags()[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_TRUE(same_vector(x.position_enu, y.position_enu)) << "tag " << x.id;
    EXPECT_EQ(x.r1, y.r1);
    EXPECT_EQ(x.tx_interval_s, y.tx_interval_s);
    EXPECT_EQ(x.boundary, y.boundary);
  }
  ASSERT_EQ(a.rfid.size(), b.rfid.size());
  for (std::size_t i = 0; i < a.rfid.size(); ++i) {
    EXPECT_TRUE(same_double(a.rfid[i].t, b.rfid[i].t));
    EXPECT_EQ(a.rfid[i].antenna, b.rfid[i].antenna);
    EXPECT_EQ(a.rfid[i].tag_id, b.rfid[i].tag_id);
    EXPECT_TRUE(same_double(a.rfid[i].rssi, b.rfid[i].rssi));
  }
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    EXPECT_TRUE(same_double(a.imu[i].t, b.imu[i].t));
    EXPECT_TRUE(same_vector(a.imu[i].accel, b.imu[i].accel));
    EXPECT_TRUE(same_vector(a.imu[i].gyro, b.imu[i].gyro));
  }
  ASSERT_EQ(a.wheel.size(), b.wheel.size());
  for (std::size_t i = 0; i < a.wheel.size(); ++i) {
    EXPECT_TRUE(same_double(a.wheel[i].t, b.wheel[i].t));
    EXPECT_TRUE(same_double(a.wheel[i].speed, b.wheel[i].speed));
  }
  ASSERT_EQ(a.compass.size(), b.compass.size());
  for (std::size_t i = 0; i < a.compass.size(); ++i) {
    EXPECT_TRUE(same_double(a.compass[i].t, b.compass[i].t));
    EXPECT_TRUE(same_double(a.compass[i].yaw, b.compass[i].yaw));
  }
  ASSERT_EQ(a.groundtruth.size(), b.groundtruth.size());
  for (std::size_t i = 0; i < a.groundtruth.size(); ++i) {
    EXPECT_TRUE(same_double(a.groundtruth[i].t, b.groundtruth[i].t));
    EXPECT_TRUE(same_vector(a.groundtruth[i].position, b.groundtruth[i].position));
    EXPECT_TRUE(same_double(a.groundtruth[i].yaw, b.groundtruth[i].yaw));
    EXPECT_TRUE(same_double(a.groundtruth[i].speed, b.groundtruth[i].speed));
    EXPECT_EQ(a.groundtruth[i].lane, b.groundtruth[i].lane);
  }
}

const std::array<const char*, 7> kAllFiles{"dataset.yaml",   "tags.csv",  "rfid.csv",
                                           "imu.csv",        "wheel.csv", "compass.csv",
                                           "groundtruth.csv"};

TEST(DatasetRoundTrip, WriteThenReadGivesTheSameDataset) {
  ScratchDir dir;
  const Dataset original = example_dataset();
  write_dataset(original, dir.str());
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings, IsEmpty()) << test::dump(report);
  expect_same(original, read);
  expect_same(original, read_dataset(dir.str()));
}

TEST(DatasetRoundTrip, InputsAreEverythingButTheGroundTruth) {
  ScratchDir dir;
  const Dataset original = example_dataset();
  ASSERT_FALSE(original.groundtruth.empty());
  write_dataset(original, dir.str());
  // A ground truth that read_dataset refuses does not stop the read of a method's inputs.
  test::append_line(dir.file("groundtruth.csv"), "not,a,row");
  EXPECT_THROW((void)read_dataset(dir.str()), Error);
  const Dataset inputs = read_dataset_inputs(dir.str());
  EXPECT_TRUE(inputs.groundtruth.empty());
  Dataset without_truth = original;
  without_truth.groundtruth.clear();
  expect_same(without_truth, inputs);
}

TEST(DatasetRoundTrip, ALargeImuFileIsParsedOnItsOwnThreadWithTheSameResult) {
  // Above 1 MiB imu.csv is parsed on a second thread (below it on the caller's): both paths
  // must give the same dataset and the same report.
  ScratchDir dir;
  Dataset original = example_dataset();
  original.imu = imu_rows(12000);
  write_dataset(original, dir.str());
  ASSERT_GE(std::filesystem::file_size(dir.file("imu.csv")), std::uintmax_t{1} << 20);
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  expect_same(original, read);
}

TEST(DatasetRoundTrip, AnImuFileReadInTwoPiecesGivesTheOnePassResultAndReport) {
  // A few MiB of imu.csv is cut in two (the second thread parses the head, the caller the
  // tail): clean, the records are the one-pass records; with a bad number or a time step back
  // in either piece, the report is the one-pass report (file, line, field).
  ScratchDir dir;
  Dataset original = example_dataset();
  constexpr int kRows = 40000;
  original.imu = imu_rows(kRows);
  write_dataset(original, dir.str());
  ASSERT_GE(std::filesystem::file_size(dir.file("imu.csv")), std::uintmax_t{3} << 20);
  Dataset read;
  ASSERT_TRUE(validate_dataset(dir.str(), &read).ok());
  expect_same(original, read);
  const std::string clean = test::read_text(dir.file("imu.csv"));
  // Line 2 is the first data row; line kRows + 1 the last.
  for (const std::size_t line : {std::size_t{10}, std::size_t{kRows / 2}, std::size_t{kRows - 5}}) {
    test::write_text(dir.file("imu.csv"), clean);
    for (const auto& [row, field] :
         {std::pair<std::string, std::string>{"5,0,0,9.8,0,0,nope", "gz"},
          {"0.001,0,0,9.8,0,0,0", "t"}}) {
      test::replace_line(dir.file("imu.csv"), line, row);
      const ValidationReport report = validate_dataset(dir.str());
      ASSERT_EQ(report.errors.size(), 1u) << test::dump(report);
      EXPECT_EQ(report.errors[0].where.line, line) << test::dump(report);
      EXPECT_EQ(report.errors[0].where.field, field);
      test::write_text(dir.file("imu.csv"), clean);
    }
  }
}

TEST(DatasetRoundTrip, ExtremeDoublesSurviveExactly) {
  ScratchDir dir;
  Dataset d = example_dataset();
  const std::array<double, 8> values{0.1,
                                     1.0 / 3.0,
                                     -0.0,
                                     std::numeric_limits<double>::denorm_min(),
                                     std::numeric_limits<double>::min(),
                                     std::nextafter(1.0, 2.0),
                                     9.80665,
                                     -159.99999999999997};
  d.imu.clear();
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    d.imu.push_back({1000.0 + 0.001 * static_cast<double>(i), Eigen::Vector3d(v, -v, v / 7.0),
                     Eigen::Vector3d(v / 10.0, 0.0, -v / 10.0)});
  }
  write_dataset(d, dir.str());
  expect_same(d, read_dataset(dir.str()));
}

TEST(DatasetRoundTrip, WriterIsByteDeterministic) {
  ScratchDir first_dir, dummy;
  const std::string first = first_dir.str() + "/a";
  const std::string second = first_dir.str() + "/b";
  const std::string third = first_dir.str() + "/c";
  write_dataset(example_dataset(), first);
  write_dataset(example_dataset(), second);
  // write -> read -> write is also a fixed point: the reader loses nothing the writer prints.
  write_dataset(read_dataset(first), third);
  for (const char* name : kAllFiles) {
    const std::string a = read_text(first + "/" + name);
    ASSERT_FALSE(a.empty()) << name;
    EXPECT_EQ(a, read_text(second + "/" + name)) << name;
    EXPECT_EQ(a, read_text(third + "/" + name)) << name;
  }
}

TEST(DatasetRoundTrip, WritesShortestNumbers) {
  ScratchDir dir;
  write_dataset(example_dataset(), dir.str());
  const std::string wheel = read_text(dir.file("wheel.csv"));
  // 0.005 and 10 + 1/3: shortest round-trip text, not %.17g noise.
  EXPECT_THAT(wheel, ::testing::StartsWith("t,speed\n0.005,10.333333333333334\n"));
  const std::string tags = read_text(dir.file("tags.csv"));
  EXPECT_THAT(tags,
              ::testing::StartsWith("tag_id,x,y,z,r1,tx_interval,boundary\n7,10,3.5,0,-70,3,2\n"
                                    "8,20.1,-3.5,0.30000000000000004,,,-1\n"));
}

TEST(DatasetRoundTrip, OptionalFilesMayBeAbsent) {
  ScratchDir dir;
  Dataset d = example_dataset();
  d.groundtruth.clear();
  d.wheel.clear();
  d.meta.wheel = SensorInfo{};
  d.compass.clear();
  d.meta.compass = SensorInfo{};
  write_dataset(d, dir.str());
  EXPECT_FALSE(std::filesystem::exists(dir.file("groundtruth.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("wheel.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("compass.csv")));

  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  // Absent sensor files are warnings (usable, but worth knowing); absent ground truth is not.
  EXPECT_THAT(report.warnings,
              ::testing::UnorderedElementsAre(test::IssueAt("wheel.csv", 0, "", "absent"),
                                              test::IssueAt("compass.csv", 0, "", "absent")))
      << test::dump(report);
  expect_same(d, read);
  EXPECT_FALSE(read.meta.wheel.present);
  EXPECT_TRUE(read.meta.imu.present);
}

TEST(DatasetRoundTrip, MinimalDatasetIsOnlyTheYaml) {
  ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), "format_version: 1\n");
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_EQ(report.warnings.size(), 4U) << test::dump(report);  // imu, wheel, compass, rfid
  EXPECT_TRUE(read.imu.empty());
  EXPECT_TRUE(read.tags.empty());
  EXPECT_EQ(read.meta.rssi_unit, RssiUnit::kDbm);
  EXPECT_EQ(read.meta.rssi_min, -130.0);
  EXPECT_FALSE(read.meta.origin.has_value());
}

TEST(DatasetRoundTrip, NonFiniteValueIsRefusedByTheWriter) {
  ScratchDir dir;
  Dataset d = example_dataset();
  d.imu[3].gyro.y() = std::numeric_limits<double>::quiet_NaN();
  try {
    write_dataset(d, dir.str());
    FAIL() << "expected tagnav::Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.issues().front(), test::IssueAt("imu.csv", 5, "gy", "non-finite"));
  }
}

TEST(DatasetSummary, CountsRatesAndDuration) {
  const Dataset d = example_dataset();
  const DatasetSummary s = summarise(d);
  EXPECT_EQ(s.tags, 3U);
  EXPECT_EQ(s.antennas, 2U);
  EXPECT_EQ(s.rfid_antennas_heard, 2U);
  EXPECT_EQ(s.rfid_tags_heard, 3U);
  ASSERT_EQ(s.sensors.size(), 5U);
  EXPECT_EQ(s.sensors[0].name, "imu");
  EXPECT_EQ(s.sensors[0].records, 20U);
  // 20 samples 0.01 s apart: 19 intervals over 0.19 s = 100 Hz (round-off of 0.01 * i).
  constexpr double kRateTol = 1e-9;
  EXPECT_NEAR(s.sensors[0].measured_rate_hz, 100.0, kRateTol);
  EXPECT_EQ(s.sensors[0].declared_rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(s.t_start, 0.0);
  EXPECT_DOUBLE_EQ(s.t_end, 0.2);  // the last ground-truth epoch
  EXPECT_DOUBLE_EQ(s.duration_s, 0.2);
  EXPECT_EQ(s.lanes, 2U);
  EXPECT_EQ(to_string(s.rssi_unit), "dbm");
}

}  // namespace
}  // namespace tagnav::io
