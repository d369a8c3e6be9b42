// Dataset format version 2 (docs/dataset-format.md): ranges.csv, gnss.csv, odometry.csv and a
// position-only ground truth. Round trips are exact; every error names file, line and field;
// geodetic GNSS fixes are converted as WGS-84 says (checked against closed-form ECEF points);
// version-1 datasets are read exactly as before.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <set>
#include <string>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_summary.hpp"
#include "tagnav/io/groundtruth.hpp"

namespace tagnav::io {
namespace {

using test::IssueAt;
using test::read_text;
using test::replace_line;
using test::ScratchDir;
using test::write_text;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;
using ::testing::StartsWith;

bool same_double(double a, double b) { return std::signbit(a) == std::signbit(b) && a == b; }

void expect_same_v2(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.meta.format_version, b.meta.format_version);
  for (const auto& [x, y] :
       {std::pair{&a.meta.ranges, &b.meta.ranges}, std::pair{&a.meta.gnss, &b.meta.gnss},
        std::pair{&a.meta.odometry, &b.meta.odometry}}) {
    EXPECT_EQ(x->present, y->present);
    EXPECT_TRUE(same_double(x->rate_hz, y->rate_hz));
    EXPECT_TRUE(same_double(x->noise_sigma, y->noise_sigma));
  }
  ASSERT_EQ(a.ranges.size(), b.ranges.size());
  for (std::size_t i = 0; i < a.ranges.size(); ++i) {
    EXPECT_TRUE(same_double(a.ranges[i].t, b.ranges[i].t));
    EXPECT_EQ(a.ranges[i].antenna, b.ranges[i].antenna);
    EXPECT_EQ(a.ranges[i].tag_id, b.ranges[i].tag_id);
    EXPECT_TRUE(same_double(a.ranges[i].range_m, b.ranges[i].range_m)) << i;
    EXPECT_TRUE(same_double(a.ranges[i].sigma_m, b.ranges[i].sigma_m)) << i;
  }
  ASSERT_EQ(a.gnss.size(), b.gnss.size());
  for (std::size_t i = 0; i < a.gnss.size(); ++i) {
    EXPECT_TRUE(same_double(a.gnss[i].t, b.gnss[i].t));
    for (Eigen::Index k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_double(a.gnss[i].position[k], b.gnss[i].position[k])) << i << " " << k;
    }
    EXPECT_TRUE(same_double(a.gnss[i].sigma_h_m, b.gnss[i].sigma_h_m));
    EXPECT_TRUE(same_double(a.gnss[i].sigma_v_m, b.gnss[i].sigma_v_m));
    EXPECT_EQ(a.gnss[i].speed_mps, b.gnss[i].speed_mps);
    EXPECT_EQ(a.gnss[i].course_rad, b.gnss[i].course_rad);
  }
  ASSERT_EQ(a.odometry.size(), b.odometry.size());
  for (std::size_t i = 0; i < a.odometry.size(); ++i) {
    EXPECT_TRUE(same_double(a.odometry[i].t, b.odometry[i].t));
    EXPECT_TRUE(same_double(a.odometry[i].speed_mps, b.odometry[i].speed_mps));
    EXPECT_TRUE(same_double(a.odometry[i].yaw_rate_rad_s, b.odometry[i].yaw_rate_rad_s));
  }
  ASSERT_EQ(a.groundtruth.size(), b.groundtruth.size());
  for (std::size_t i = 0; i < a.groundtruth.size(); ++i) {
    EXPECT_TRUE(same_double(a.groundtruth[i].yaw, b.groundtruth[i].yaw)) << i;
    EXPECT_TRUE(same_double(a.groundtruth[i].speed, b.groundtruth[i].speed)) << i;
  }
  EXPECT_EQ(a.groundtruth_yaw_derived, b.groundtruth_yaw_derived);
  EXPECT_EQ(a.groundtruth_speed_derived, b.groundtruth_speed_derived);
}

TEST(DatasetV2, WriteThenReadGivesTheSameDataset) {
  ScratchDir dir;
  const Dataset original = test::example_v2_dataset();
  write_dataset(original, dir.str());
  EXPECT_THAT(read_text(dir.file("dataset.yaml")), HasSubstr("\nformat_version: 2\n"));
  EXPECT_THAT(read_text(dir.file("ranges.csv")),
              StartsWith("t,antenna,tag_id,range_m,range_sigma_m\n0.05,0,7,4.25,0.1\n"
                         "0.05,0,8,0.3333333333333333,\n"));
  EXPECT_THAT(read_text(dir.file("gnss.csv")),
              StartsWith("t,x,y,z,sigma_h_m,sigma_v_m,speed_mps,course_rad\n"
                         "0,0.1,1.8,0.3,1.5,3,13.9,0.0012\n0.1,1.4,1.7,,2.5,,13.8,\n"));
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings, IsEmpty()) << test::dump(report);
  expect_same_v2(original, read);
  // write -> read -> write is a fixed point (a subfolder: one ScratchDir per test).
  const std::string again = dir.str() + "/again";
  write_dataset(read, again);
  for (const char* name : {"dataset.yaml", "ranges.csv", "gnss.csv", "odometry.csv"}) {
    const std::string first = read_text(dir.file(name));
    ASSERT_FALSE(first.empty()) << name;
    EXPECT_EQ(first, read_text(again + "/" + name)) << name;
  }
}

TEST(DatasetV2, DatasetWithoutNewSensorsIsWrittenAsVersion1) {
  ScratchDir dir;
  Dataset d = test::example_dataset();
  d.meta.format_version = kDatasetFormatVersion;  // in memory: the newest; on disk: what it needs
  write_dataset(d, dir.str());
  EXPECT_THAT(read_text(dir.file("dataset.yaml")), HasSubstr("\nformat_version: 1\n"));
  for (const char* name : {"ranges.csv", "gnss.csv", "odometry.csv"}) {
    EXPECT_FALSE(std::filesystem::exists(dir.file(name))) << name;
  }
  EXPECT_THAT(read_text(dir.file("groundtruth.csv")), StartsWith("t,x,y,z,yaw,speed,lane\n"));
  EXPECT_EQ(read_dataset(dir.str()).meta.format_version, 1);
}

TEST(DatasetV2, SummaryListsTheNewSensorsOnlyWhenPresent) {
  const DatasetSummary v1 = summarise(test::example_dataset());
  ASSERT_EQ(v1.sensors.size(), 5U);
  EXPECT_EQ(v1.sensors.back().name, "groundtruth");
  const DatasetSummary v2 = summarise(test::example_v2_dataset());
  ASSERT_EQ(v2.sensors.size(), 8U);
  EXPECT_EQ(v2.sensors[4].name, "ranges");
  EXPECT_EQ(v2.sensors[4].records, 3U);
  EXPECT_EQ(v2.sensors[5].name, "gnss");
  EXPECT_EQ(v2.sensors[5].declared_rate_hz, 1.0);
  EXPECT_EQ(v2.sensors[6].name, "odometry");
  EXPECT_NEAR(v2.sensors[6].measured_rate_hz, 50.0, 1e-9);  // 3 steps of 0.02 s
  EXPECT_TRUE(v2.sensors[7].note.empty());
}

// ----- position-only ground truth ---------------------------------------------------------

TEST(DatasetV2, PositionOnlyGroundTruthIsDerivedAndSaidSo) {
  ScratchDir dir;
  Dataset d = test::example_v2_dataset();
  write_dataset(d, dir.str());
  // A track with positions only, at 10 Hz along +x at 5 m/s with a standstill at the end.
  write_text(dir.file("groundtruth.csv"),
             "t,x,y,z\n0,0,1.75,0\n0.1,0.5,1.75,0\n0.2,1,1.75,0\n0.3,1.5,1.75,0\n0.4,1.5,1.75,0\n");
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings, Contains(IssueAt("groundtruth.csv", 1, "yaw,speed",
                                                "column absent: derived from the positions")));
  ASSERT_EQ(read.groundtruth.size(), 5U);
  EXPECT_TRUE(read.groundtruth_yaw_derived);
  EXPECT_TRUE(read.groundtruth_speed_derived);
  constexpr double kTol = 1e-12;  // a few roundings of 0.5 / 0.1
  EXPECT_NEAR(read.groundtruth[1].speed, 5.0, kTol);
  EXPECT_NEAR(read.groundtruth[3].speed, 2.5, kTol);  // central over the stop
  EXPECT_NEAR(read.groundtruth[4].speed, 0.0, kTol);
  for (const auto& row : read.groundtruth) EXPECT_EQ(row.yaw, 0.0);
  const DatasetSummary summary = summarise(read);
  EXPECT_EQ(summary.sensors.back().note, "yaw, speed derived from positions");
  // The writer leaves the derived columns out again, so reading it back derives the same.
  const std::string again = dir.str() + "/again";
  write_dataset(read, again);
  EXPECT_THAT(read_text(again + "/groundtruth.csv"), StartsWith("t,x,y,z,lane\n"));
  expect_same_v2(read, read_dataset(again));
}

TEST(DatasetV2, OnlyTheAbsentColumnIsDerived) {
  ScratchDir dir;
  write_dataset(test::example_v2_dataset(), dir.str());
  write_text(dir.file("groundtruth.csv"), "t,x,y,z,yaw\n0,0,0,0,0.25\n1,0,2,0,0.5\n");
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings, Contains(IssueAt("groundtruth.csv", 1, "speed", "derived")));
  EXPECT_FALSE(read.groundtruth_yaw_derived);
  EXPECT_EQ(read.groundtruth[1].yaw, 0.5);  // as given, not atan2 (= pi/2)
  EXPECT_DOUBLE_EQ(read.groundtruth[1].speed, 2.0);
}

TEST(GroundTruthDerivation, CircleHasNoYawLagAndTheChordSpeedFactor) {
  // 10 Hz at 10 m/s on R = 40 m (docs/dataset-format.md): theta = v dt / R = 0.025 rad.
  constexpr double kR = 40.0, kV = 10.0, kDt = 0.1;
  std::vector<GroundTruthRecord> track;
  for (int i = 0; i <= 50; ++i) {
    const double phi = kV * kDt * i / kR;
    track.push_back({kDt * i, Eigen::Vector3d(kR * std::sin(phi), kR * (1.0 - std::cos(phi)), 0),
                     0.0, 0.0, -1});
  }
  derive_groundtruth_motion(track, true, true);
  const double theta = kV * kDt / kR;
  constexpr double kTol = 1e-9;  // double round-off of positions ~40 m over 0.2 s
  for (std::size_t i = 1; i + 1 < track.size(); ++i) {
    const double true_yaw = kV * track[i].t / kR;  // heading of the tangent, CCW from east
    EXPECT_NEAR(track[i].yaw, true_yaw, kTol) << i;
    EXPECT_NEAR(track[i].speed, kV * std::sin(theta) / theta, kTol) << i;
  }
  // The documented 0.01 %: 1 - sin(theta) / theta = theta^2 / 6 + O(theta^4) = 1.04e-4.
  EXPECT_NEAR(1.0 - std::sin(theta) / theta, theta * theta / 6.0, 1e-8);
}

TEST(GroundTruthDerivation, StandstillHoldsTheLastYawAndGapsUseTheNearSide) {
  std::vector<GroundTruthRecord> track{
      {0.0, Eigen::Vector3d(0, 0, 0), 9.0, 9.0, -1},  // before moving: the first moving yaw
      {0.5, Eigen::Vector3d(0, 0, 0), 9.0, 9.0, -1},
      {1.0, Eigen::Vector3d(0, 1, 0), 9.0, 9.0, -1},  // moving north
      {1.5, Eigen::Vector3d(0, 2, 0), 9.0, 9.0, -1},
      {2.0, Eigen::Vector3d(0, 2, 0), 9.0, 9.0, -1},  // stopped: yaw held
      {2.5, Eigen::Vector3d(0, 2, 0), 9.0, 9.0, -1},
      {10.0, Eigen::Vector3d(-8, 2, 0), 9.0, 9.0, -1},  // after a 7.5 s gap, alone
  };
  derive_groundtruth_motion(track, true, true);
  const double north = std::numbers::pi / 2;
  EXPECT_DOUBLE_EQ(track[0].speed, 0.0);
  EXPECT_DOUBLE_EQ(track[0].yaw, std::atan2(1.0, 0.0));  // the first moving row's (row 1)
  EXPECT_DOUBLE_EQ(track[1].speed, 1.0);                 // central: 1 m in 1 s
  EXPECT_DOUBLE_EQ(track[2].yaw, north);
  EXPECT_DOUBLE_EQ(track[5].speed, 0.0);  // one-sided to row 4: the gap to row 6 is not used
  EXPECT_DOUBLE_EQ(track[5].yaw, north);  // held
  // Row 6 has no neighbour within 1 s: the nearer one (row 5) all the same, heading west.
  EXPECT_DOUBLE_EQ(track[6].speed, 8.0 / 7.5);
  EXPECT_DOUBLE_EQ(track[6].yaw, std::numbers::pi);
}

TEST(GroundTruthDerivation, RefusesBadOptions) {
  std::vector<GroundTruthRecord> track;
  EXPECT_THROW(derive_groundtruth_motion(track, true, true, {0.0, 0.1}), Error);
  EXPECT_THROW(derive_groundtruth_motion(track, true, true, {1.0, -1.0}), Error);
}

// ----- errors with file, line and field ---------------------------------------------------

class DatasetV2Validation : public test::DatasetOnDisk {
 protected:
  DatasetV2Validation() : DatasetOnDisk(test::example_v2_dataset()) {}
};

TEST_F(DatasetV2Validation, RangeErrors) {
  replace_line(file("ranges.csv"), 2, "0.05,5,7,4.25,0.1");  // antenna not declared
  replace_line(file("ranges.csv"), 3, "0.05,0,99,1,");       // unknown anchor
  append_line_to("ranges.csv", "0.2,0,7,-0.5,0.1");          // negative distance
  append_line_to("ranges.csv", "0.3,0,7,2,0");               // a stated sigma of 0
  append_line_to("ranges.csv", "0.1,0,7,2,0.1");             // time going back
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("ranges.csv", 2, "antenna", "not declared")));
  EXPECT_THAT(report.errors, Contains(IssueAt("ranges.csv", 3, "tag_id", "unknown tag id 99")));
  EXPECT_THAT(report.errors,
              Contains(IssueAt("ranges.csv", 5, "range_m", "outside the plausible range")));
  EXPECT_THAT(report.errors,
              Contains(IssueAt("ranges.csv", 6, "range_sigma_m", "not a usable 1-sigma")));
  EXPECT_THAT(report.errors, Contains(IssueAt("ranges.csv", 7, "t", "non-decreasing")))
      << test::dump(report);
}

TEST_F(DatasetV2Validation, RangesNeedTags) {
  std::filesystem::remove(file("tags.csv"));
  std::filesystem::remove(file("rfid.csv"));
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("tags.csv", 0, "", "ranges.csv refers to tag / anchor ids")));
}

TEST_F(DatasetV2Validation, GnssRowErrors) {
  replace_line(file("gnss.csv"), 2, "0,,1.8,0.3,1.5,3,13.9,0.0012");  // an empty fix
  replace_line(file("gnss.csv"), 3, "0.1,1.4,1.7,0.2,2.5,,13.8,");    // height without sigma
  replace_line(file("gnss.csv"), 4, "0.2,2.8,1.75,,0.02,0.04,,");     // sigma without height
  append_line_to("gnss.csv", "0.3,3,1.75,,0,,,");                     // sigma_h 0
  append_line_to("gnss.csv", "0.4,3,1.75,,1,,-2,");                   // negative ground speed
  append_line_to("gnss.csv", "0.5,3,1.75,,1,,,90");                   // degrees as radians
  append_line_to("gnss.csv", "0.5,3,1.75,,1,,,");                     // valid
  append_line_to("gnss.csv", "0.5,3,1.75,,1,,,");                     // time not increasing
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 2, "x", "a GNSS outage is the absence")));
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 3, "sigma_v_m", "a height needs")));
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 4, "z", "without a height")));
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 5, "sigma_h_m", "not a usable")));
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 6, "speed_mps", "outside")));
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 7, "course_rad", "degrees?")));
  EXPECT_THAT(report.errors, Contains(IssueAt("gnss.csv", 9, "t", "strictly increasing")))
      << test::dump(report);
}

TEST_F(DatasetV2Validation, GnssHeaderErrors) {
  write_text(file("gnss.csv"), "t,x,y,sigma_h_m,course_deg\n0,1,2,1.5,90\n");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("gnss.csv", 1, "course_deg", "pi/2 - course_deg * pi/180")));
  write_text(file("gnss.csv"), "t,x,y,lat,lon,sigma_h_m\n0,1,2,35,139,1.5\n");
  EXPECT_THAT(validate().errors, Contains(IssueAt("gnss.csv", 1, "x,y", "both")));
  write_text(file("gnss.csv"), "t,x,sigma_h_m\n0,1,1.5\n");
  EXPECT_THAT(validate().errors, Contains(IssueAt("gnss.csv", 1, "x,y", "incomplete")));
  write_text(file("gnss.csv"), "t,x,y\n0,1,2\n");
  EXPECT_THAT(validate().errors, Contains(IssueAt("gnss.csv", 1, "sigma_h_m", "missing column")));
}

TEST_F(DatasetV2Validation, GeodeticGnssNeedsAnOrigin) {
  replace_line(file("dataset.yaml"), 3, "# no origin");
  replace_line(file("dataset.yaml"), 4, "#");
  replace_line(file("dataset.yaml"), 5, "#");
  replace_line(file("dataset.yaml"), 6, "#");
  write_text(file("tags.csv"), "tag_id,x,y,z\n7,0,0,0\n8,1,0,0\n123456789012,2,0,0\n");
  write_text(file("gnss.csv"), "t,lat,lon,sigma_h_m\n0,35.68,139.76,1.5\n");
  const auto report = validate();
  EXPECT_THAT(report.errors,
              Contains(IssueAt("dataset.yaml", 0, "origin", "gnss.csv gives lat,lon")))
      << test::dump(report);
}

TEST_F(DatasetV2Validation, OdometryErrors) {
  replace_line(file("odometry.csv"), 2, "0,10,40");     // 40 rad/s: degrees?
  replace_line(file("odometry.csv"), 3, "0.02,abc,0");  // bad number
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("odometry.csv", 2, "yaw_rate_rad_s", "outside")));
  EXPECT_THAT(report.errors, Contains(IssueAt("odometry.csv", 3, "speed_mps", "bad number")))
      << test::dump(report);
}

TEST_F(DatasetV2Validation, TruncatedLastRowIsRefused) {
  const std::string text = read_text(file("odometry.csv"));
  write_text(file("odometry.csv"), text + "0.1,10.4");  // the recorder stopped mid-row
  EXPECT_THAT(validate().errors, Contains(IssueAt("odometry.csv", 6, "", "looks truncated")));
}

TEST_F(DatasetV2Validation, UnsupportedVersion) {
  replace_line(file("dataset.yaml"), 2, "format_version: 3");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("dataset.yaml", 2, "format_version",
                               "unsupported format version 3 (this build reads versions 1 to 2)")));
}

// ----- version 1 is read unchanged ----------------------------------------------------------

TEST_F(DatasetV2Validation, Version1IgnoresTheNewFilesWithAWarning) {
  // The example's dataset.yaml declares the v2 sensors: drop them and declare version 1.
  Dataset d = test::example_v2_dataset();
  d.meta.ranges = d.meta.gnss = d.meta.odometry = SensorInfo{};
  const std::string v1 = dir_.str() + "/v1";  // (one ScratchDir per test: its name is the test's)
  Dataset without = d;
  without.ranges.clear();
  without.gnss.clear();
  without.odometry.clear();
  write_dataset(without, v1);
  for (const char* name : {"ranges.csv", "gnss.csv", "odometry.csv"}) {
    std::filesystem::copy_file(file(name), v1 + "/" + name);
  }
  Dataset read;
  const ValidationReport report = validate_dataset(v1, &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings, Contains(IssueAt("ranges.csv", 0, "",
                                                "not read: dataset format version 1 has no "
                                                "ranges.csv (set 'format_version: 2'")));
  EXPECT_THAT(report.warnings, Contains(IssueAt("gnss.csv", 0, "", "not read")));
  EXPECT_TRUE(read.ranges.empty());
  EXPECT_TRUE(read.gnss.empty());
  EXPECT_TRUE(read.odometry.empty());
  EXPECT_FALSE(read.meta.gnss.present);
}

TEST(DatasetV2Version1, NewKeysAndPositionOnlyTruthAreVersion1Errors) {
  ScratchDir dir;
  write_text(dir.file("dataset.yaml"),
             "format_version: 1\nsensors:\n  gnss: {rate_hz: 1, noise_sigma: 1}\n");
  auto report = validate_dataset(dir.str());
  EXPECT_THAT(report.errors,
              Contains(IssueAt("dataset.yaml", 3, "sensors.gnss", "unknown key 'gnss'")))
      << test::dump(report);
  write_dataset(test::example_dataset(), dir.str());  // written as version 1
  write_text(dir.file("groundtruth.csv"), "t,x,y,z\n0,0,0,0\n1,1,0,0\n");
  report = validate_dataset(dir.str());
  EXPECT_THAT(report.errors, Contains(IssueAt("groundtruth.csv", 1, "yaw", "missing column")))
      << test::dump(report);
}

// ----- WGS-84 positions -------------------------------------------------------------------

// Closed-form ECEF of points on the equator and on the prime meridian, seen from the origin
// (0 deg, 0 deg, 0 m), where east = ECEF y, north = ECEF z, up = ECEF x - a: an independent
// check of the conversion (GeographicLib LocalCartesian through geo::LocalFrame).
TEST(DatasetV2Geodetic, LatLonConvertAsWgs84Says) {
  constexpr double kA = 6378137.0;            // WGS-84 semi-major axis [m]
  constexpr double kF = 1.0 / 298.257223563;  // flattening
  constexpr double kE2 = kF * (2.0 - kF);     // first eccentricity squared
  constexpr double kDeg = std::numbers::pi / 180.0;
  const double lon = 0.001 * kDeg, lat = 0.002 * kDeg;
  const double n = kA / std::sqrt(1.0 - kE2 * std::sin(lat) * std::sin(lat));
  const Eigen::Vector3d east_point(kA * std::sin(lon), 0.0, kA * (std::cos(lon) - 1.0));
  const Eigen::Vector3d north_point(0.0, n * (1.0 - kE2) * std::sin(lat), n * std::cos(lat) - kA);
  const Eigen::Vector3d raised(0.0, 0.0, 25.0);  // 25 m above the origin

  ScratchDir dir;
  Dataset d = test::example_v2_dataset();
  d.meta.origin = GeodeticOrigin{0.0, 0.0, 0.0};
  write_dataset(d, dir.str());
  write_text(dir.file("gnss.csv"),
             "t,lat,lon,h,sigma_h_m,sigma_v_m\n"
             "0,0,0.001,0,1,2\n"
             "1,0.002,0,0,1,2\n"
             "2,0,0,25,1,2\n"
             "3,0,0.001,,1,\n");  // a 2-D fix: converted at the origin's height, z = 0
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  ASSERT_EQ(read.gnss.size(), 4U);
  constexpr double kTol = 1e-6;  // GeographicLib is exact to ~1e-9 m at this range
  EXPECT_LT((read.gnss[0].position - east_point).norm(), kTol) << read.gnss[0].position;
  EXPECT_LT((read.gnss[1].position - north_point).norm(), kTol) << read.gnss[1].position;
  EXPECT_LT((read.gnss[2].position - raised).norm(), kTol);
  EXPECT_NEAR(read.gnss[3].position.x(), east_point.x(), kTol);
  EXPECT_EQ(read.gnss[3].position.z(), 0.0);
  EXPECT_EQ(read.gnss[3].sigma_v_m, 0.0);
  EXPECT_NEAR(east_point.x(), 111.31949078762194, 1e-9);  // a * sin(0.001 deg), for the reader
}

}  // namespace
}  // namespace tagnav::io

namespace tagnav::io {
namespace {

std::string data_dir(const std::string& name) {
  const char* source = std::getenv("TAGNAV_SOURCE_DIR");
  return std::string(source != nullptr ? source : ".") + "/tests/data/" + name;
}

// issue 12 "Done when": a UWB-style dataset and a GNSS-outage dataset read with no tricks.
TEST(DatasetV2TestData, UwbRobotHasRangesToFourAnchorsAndOdometryOnly) {
  Dataset d;
  const ValidationReport report = validate_dataset(data_dir("uwb_robot"), &d);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  EXPECT_EQ(d.meta.format_version, 2);
  EXPECT_EQ(d.tags.size(), 4U);
  EXPECT_TRUE(d.rfid.empty());
  EXPECT_TRUE(d.imu.empty());
  EXPECT_FALSE(d.ranges.empty());
  EXPECT_FALSE(d.odometry.empty());
  std::set<TagId> anchors;
  for (const auto& r : d.ranges) anchors.insert(r.tag_id);
  EXPECT_EQ(anchors.size(), 4U);
}

TEST(DatasetV2TestData, GnssOutageHasAGapWithTheTagsInside) {
  Dataset d;
  const ValidationReport report = validate_dataset(data_dir("gnss_outage"), &d);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  ASSERT_FALSE(d.gnss.empty());
  ASSERT_FALSE(d.rfid.empty());
  // The longest gap between fixes holds every RFID reading (the tunnel is the outage).
  std::size_t gap = 1;
  for (std::size_t i = 2; i < d.gnss.size(); ++i) {
    if (d.gnss[i].t - d.gnss[i - 1].t > d.gnss[gap].t - d.gnss[gap - 1].t) gap = i;
  }
  EXPECT_GT(d.gnss[gap].t - d.gnss[gap - 1].t, 5.0);
  EXPECT_GT(d.rfid.front().t, d.gnss[gap - 1].t);
  EXPECT_LT(d.rfid.back().t, d.gnss[gap].t);
  EXPECT_FALSE(d.imu.empty());
  EXPECT_FALSE(d.wheel.empty());
  EXPECT_FALSE(d.compass.empty());
}

}  // namespace
}  // namespace tagnav::io
