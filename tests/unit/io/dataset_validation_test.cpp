// Every validation fault class is reported with its file, line, field and what was expected;
// problems are collected (not just the first) and capped per file.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io {
namespace {

using test::append_line;
using test::IssueAt;
using test::replace_line;
using ::testing::Contains;
using ::testing::IsEmpty;
using ::testing::SizeIs;

// GIVEN a valid example dataset on disk, WHEN one file is damaged, THEN validation names it.
using DatasetValidation = test::DatasetOnDisk;

TEST_F(DatasetValidation, BadNumber) {
  replace_line(file("imu.csv"), 3, "0.01,abc,-0.2,9.80665,0,0,0.01");
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("imu.csv", 3, "ax", "bad number 'abc'")))
      << test::dump(report);
}

TEST_F(DatasetValidation, TrailingGarbageIsABadNumber) {
  replace_line(file("imu.csv"), 3, "0.01,0.1x,-0.2,9.80665,0,0,0.01");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("imu.csv", 3, "ax", "expected a decimal number")));
}

TEST_F(DatasetValidation, NanAndInfAreRejected) {
  replace_line(file("wheel.csv"), 2, "0.005,nan");
  replace_line(file("wheel.csv"), 3, "0.015,-inf");
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("wheel.csv", 2, "speed", "not finite")));
  EXPECT_THAT(report.errors, Contains(IssueAt("wheel.csv", 3, "speed", "not finite")))
      << test::dump(report);
}

TEST_F(DatasetValidation, OverflowingNumber) {
  replace_line(file("compass.csv"), 2, "0,1e999");
  EXPECT_THAT(validate().errors, Contains(IssueAt("compass.csv", 2, "yaw", "out of range")));
}

TEST_F(DatasetValidation, MissingColumn) {
  replace_line(file("compass.csv"), 1, "t,heading");
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("compass.csv", 1, "yaw",
                                              "missing column (expected header 't,yaw')")))
      << test::dump(report);
  EXPECT_THAT(report.warnings, Contains(IssueAt("compass.csv", 1, "heading", "unknown column")));
}

TEST_F(DatasetValidation, DuplicateColumn) {
  replace_line(file("wheel.csv"), 1, "t,speed,speed");
  EXPECT_THAT(validate().errors, Contains(IssueAt("wheel.csv", 1, "speed", "duplicate column")));
}

TEST_F(DatasetValidation, WrongFieldCount) {
  replace_line(file("imu.csv"), 4, "0.02,0.2,-0.2,9.80665,0,0");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("imu.csv", 4, "",
                               "expected 7 fields (as in the header on line 1), found 6")));
}

TEST_F(DatasetValidation, TimeGoingBackwards) {
  replace_line(file("imu.csv"), 5, "0.005,0.3,-0.2,9.80665,0,0,0.03");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("imu.csv", 5, "t",
                               "time 0.005 not after the previous row's 0.02 (line 4)")));
}

TEST_F(DatasetValidation, DuplicateTimestampInStrictFile) {
  replace_line(file("wheel.csv"), 3, "0.005,10");
  EXPECT_THAT(validate().errors, Contains(IssueAt("wheel.csv", 3, "t", "strictly increasing")));
}

TEST_F(DatasetValidation, RfidAllowsEqualButNotDecreasingTimes) {
  // The example has two antennas receiving one packet at t = 0.05 (lines 2 and 3): valid.
  append_line(file("rfid.csv"), "0.1,0,7,-60");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("rfid.csv", 6, "t", "before the previous row's 0.15 (line 5)")));
}

TEST_F(DatasetValidation, UnknownTagIdInRfid) {
  append_line(file("rfid.csv"), "0.2,0,99,-60");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("rfid.csv", 6, "tag_id", "unknown tag id 99 (not in tags.csv)")));
}

TEST_F(DatasetValidation, NegativeTagId) {
  append_line(file("rfid.csv"), "0.2,0,-7,-60");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("rfid.csv", 6, "tag_id", "non-negative integer")));
}

TEST_F(DatasetValidation, DuplicateTagId) {
  append_line(file("tags.csv"), "8,1,2,3,,,-1");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("tags.csv", 5, "tag_id", "duplicate tag id 8 (first on line 3)")));
}

TEST_F(DatasetValidation, RssiOutsideDeclaredRange) {
  append_line(file("rfid.csv"), "0.2,0,7,-10");  // dataset.yaml declares [-110, -20] dBm
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("rfid.csv", 6, "rssi",
                               "-10 outside the declared RSSI range [-110, -20] dbm")));
}

TEST_F(DatasetValidation, AntennaNotDeclared) {
  append_line(file("rfid.csv"), "0.2,2,7,-60");  // 2 antennas declared: 0 and 1
  EXPECT_THAT(
      validate().errors,
      Contains(IssueAt("rfid.csv", 6, "antenna",
                       "antenna 2 not declared (dataset.yaml vehicle.antennas declares 0..1)")));
}

TEST_F(DatasetValidation, AbsurdSpeed) {
  append_line(file("wheel.csv"), "1,300");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("wheel.csv", 22, "speed",
                               "300 outside the plausible range [-100, 100] m/s")));
}

TEST_F(DatasetValidation, AbsurdAccelerationAndYawInDegrees) {
  append_line(file("imu.csv"), "1,0,0,981,0,0,0");  // cm/s^2 instead of m/s^2
  append_line(file("compass.csv"), "1,90");         // degrees instead of radians
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("imu.csv", 22, "az", "plausible range")));
  EXPECT_THAT(report.errors, Contains(IssueAt("compass.csv", 5, "yaw", "degrees?")))
      << test::dump(report);
}

TEST_F(DatasetValidation, LaneOutsideTheRoad) {
  replace_line(file("groundtruth.csv"), 2, "0,0,1.75,0,0,10,2");  // road has lanes 0 and 1
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("groundtruth.csv", 2, "lane", "outside [-1, 1]")));
}

TEST_F(DatasetValidation, EmptyFile) {
  test::write_text(file("imu.csv"), "");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("imu.csv", 0, "",
                               "empty file (expected a header row 't,ax,ay,az,gx,gy,gz')")));
}

TEST_F(DatasetValidation, OnlyCommentsIsEmpty) {
  test::write_text(file("wheel.csv"), "# nothing here\n\n");
  EXPECT_THAT(validate().errors, Contains(IssueAt("wheel.csv", 0, "", "empty file")));
}

TEST_F(DatasetValidation, HeaderOnlyIsAWarning) {
  test::write_text(file("compass.csv"), "t,yaw\n");
  const auto report = validate();
  EXPECT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings, Contains(IssueAt("compass.csv", 1, "", "no data rows")));
}

TEST_F(DatasetValidation, WrongFormatVersion) {
  replace_line(file("dataset.yaml"), 2, "format_version: 3");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("dataset.yaml", 2, "format_version",
                               "unsupported format version 3 (this build reads versions 1 to 2)")));
  replace_line(file("dataset.yaml"), 2, "format_version: 0");
  EXPECT_THAT(validate().errors, Contains(IssueAt("dataset.yaml", 2, "format_version",
                                                  "unsupported format version 0")));
}

TEST_F(DatasetValidation, MissingFormatVersion) {
  replace_line(file("dataset.yaml"), 2, "# no version");
  EXPECT_THAT(validate().errors, Contains(IssueAt("dataset.yaml", 1, "format_version", "missing")));
}

TEST_F(DatasetValidation, UnknownYamlKeys) {
  append_line(file("dataset.yaml"), "colour: blue");
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("dataset.yaml", 0, "colour", "unknown key 'colour'")))
      << test::dump(report);
}

TEST_F(DatasetValidation, UnknownNestedYamlKeyHasItsLine) {
  test::write_text(file("dataset.yaml"),
                   "format_version: 1\n"
                   "sensors:\n"
                   "  imu:\n"
                   "    rate: 100\n");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("dataset.yaml", 4, "sensors.imu.rate",
                               "unknown key 'rate' (expected one of: rate_hz, noise_sigma)")));
}

TEST_F(DatasetValidation, YamlTypeAndRangeErrors) {
  test::write_text(file("dataset.yaml"),
                   "format_version: 1\n"
                   "rssi: {unit: dbm, min: -20, max: -110}\n"
                   "vehicle:\n"
                   "  antennas:\n"
                   "    - [1, 2]\n"
                   "    - [0, 0, 0]\n"
                   "sensors:\n"
                   "  wheel: {rate_hz: fast}\n"
                   "  compass: {rate_hz: -1}\n"
                   "origin: {latitude_deg: 95, longitude_deg: 0, height_m: 0}\n");
  const auto report = validate();
  EXPECT_THAT(report.errors,
              Contains(IssueAt("dataset.yaml", 2, "rssi", "min -20 must be below max -110")));
  EXPECT_THAT(report.errors, Contains(IssueAt("dataset.yaml", 5, "vehicle.antennas[0]",
                                              "expected a list of 3 numbers")));
  EXPECT_THAT(report.errors,
              Contains(IssueAt("dataset.yaml", 8, "sensors.wheel.rate_hz", "bad number 'fast'")));
  EXPECT_THAT(report.errors, Contains(IssueAt("dataset.yaml", 9, "sensors.compass.rate_hz",
                                              "outside the valid range")));
  EXPECT_THAT(report.errors, Contains(IssueAt("dataset.yaml", 10, "origin.latitude_deg",
                                              "95 outside the valid range [-90, 90] deg")))
      << test::dump(report);
}

TEST_F(DatasetValidation, UnknownRssiUnit) {
  test::write_text(file("dataset.yaml"), "format_version: 1\nrssi:\n  unit: dB\n");
  EXPECT_THAT(validate().errors, Contains(IssueAt("dataset.yaml", 3, "rssi.unit",
                                                  "expected 'dbm' or 'normalised-255'")));
}

TEST_F(DatasetValidation, YamlSyntaxError) {
  test::write_text(file("dataset.yaml"), "format_version: 1\nrssi: [unit: dbm\nvehicle: {}\n");
  EXPECT_THAT(validate().errors, Contains(IssueAt("dataset.yaml", 0, "", "YAML syntax error")));
}

TEST_F(DatasetValidation, RfidWithoutTags) {
  std::filesystem::remove(file("tags.csv"));
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("tags.csv", 0, "", "rfid.csv refers to tag ids")));
}

TEST_F(DatasetValidation, GeodeticTagsNeedAnOrigin) {
  replace_line(file("dataset.yaml"), 3, "# origin removed");
  replace_line(file("dataset.yaml"), 4, "#");
  replace_line(file("dataset.yaml"), 5, "#");
  replace_line(file("dataset.yaml"), 6, "#");
  test::write_text(file("tags.csv"),
                   "tag_id,lat,lon,h\n7,35,139,0\n8,35,139,1\n123456789012,35,139,2\n");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("dataset.yaml", 0, "origin", "needs a geodetic origin")));
}

TEST_F(DatasetValidation, MixedTagPositionColumns) {
  test::write_text(file("tags.csv"), "tag_id,x,y,lat\n7,1,2,3\n");
  EXPECT_THAT(validate().errors,
              Contains(IssueAt("tags.csv", 1, "x,y,z", "both x,y,z and lat,lon,h")));
}

TEST_F(DatasetValidation, MissingDatasetYaml) {
  std::filesystem::remove(file("dataset.yaml"));
  EXPECT_THAT(validate().errors, Contains(IssueAt("dataset.yaml", 0, "", "missing")));
}

TEST(DatasetValidationDirectory, NotADirectory) {
  const auto report = validate_dataset("/nonexistent/tagnav/dataset");
  EXPECT_THAT(report.errors,
              ::testing::ElementsAre(IssueAt("dataset", 0, "", "not a dataset directory")));
}

TEST_F(DatasetValidation, CollectsEveryProblemAcrossFiles) {
  replace_line(file("imu.csv"), 3, "0.01,abc,-0.2,9.80665,0,0,0.01");
  replace_line(file("imu.csv"), 6, "0.04,0.4,-0.2,9.80665,0,nan,0.04");
  append_line(file("rfid.csv"), "0.2,0,99,-60");
  append_line(file("wheel.csv"), "1,300");
  const auto report = validate();
  EXPECT_THAT(report.errors, SizeIs(4)) << test::dump(report);
  try {
    (void)read_dataset(dir_.str());
    FAIL() << "read_dataset must throw on a broken dataset";
  } catch (const Error& e) {
    EXPECT_THAT(e.issues(), SizeIs(4));
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("(and 3 more)"));
  }
}

TEST_F(DatasetValidation, ReportedRowsAreLeftOutOfTheDataset) {
  replace_line(file("imu.csv"), 3, "0.01,abc,-0.2,9.80665,0,0,0.01");
  Dataset partial;
  (void)validate_dataset(dir_.str(), &partial);
  EXPECT_EQ(partial.imu.size(), 19U);
  EXPECT_EQ(partial.imu[1].t, 0.02);
}

TEST_F(DatasetValidation, ErrorsAreCappedPerFile) {
  std::string text = "t,speed\n";
  constexpr int kBadRows = 200;
  for (int i = 0; i < kBadRows; ++i) text += std::to_string(i) + ",fast\n";
  test::write_text(file("wheel.csv"), text);
  const auto report = validate();
  std::size_t wheel_errors = 0;
  for (const auto& issue : report.errors) {
    if (issue.where.file.ends_with("wheel.csv")) ++wheel_errors;
  }
  EXPECT_EQ(wheel_errors, kMaxIssuesPerFile + 1);  // 50 shown + one "... N more"
  EXPECT_THAT(report.errors,
              Contains(IssueAt("wheel.csv", 0, "", "... 150 more errors in this file not shown")));
}

TEST_F(DatasetValidation, ImuParsedOnItsOwnThreadReportsInFileOrderWithItsCap) {
  // imu.csv is parsed on a second thread into its own log (dataset_reader.cpp); the report
  // must read as a sequential one: imu.csv's issues before wheel.csv's, capped per file.
  std::string imu = "t,ax,ay,az,gx,gy,gz\n";
  constexpr int kBadImuRows = 120;
  for (int i = 0; i < kBadImuRows; ++i) imu += std::to_string(i) + ",x,0,9.8,0,0,0\n";
  test::write_text(file("imu.csv"), imu);
  test::write_text(file("wheel.csv"), "t,speed\n0,fast\n1,10\n");
  const auto report = validate();
  std::ptrdiff_t last_imu = -1;
  std::ptrdiff_t first_wheel = -1;
  std::size_t imu_errors = 0;
  for (std::size_t i = 0; i < report.errors.size(); ++i) {
    const auto& issue = report.errors[i];
    if (issue.where.file.ends_with("imu.csv")) {
      ++imu_errors;
      if (issue.where.line > 0) last_imu = static_cast<std::ptrdiff_t>(i);
    }
    if (issue.where.file.ends_with("wheel.csv") && first_wheel < 0) {
      first_wheel = static_cast<std::ptrdiff_t>(i);
    }
  }
  EXPECT_EQ(imu_errors, kMaxIssuesPerFile + 1);  // 50 shown + one "... N more"
  EXPECT_THAT(report.errors, Contains(IssueAt("imu.csv", 0, "",
                                              "... 70 more errors in this file "
                                              "not shown")));
  ASSERT_GE(first_wheel, 0);
  EXPECT_LT(last_imu, first_wheel);
}

TEST_F(DatasetValidation, LenientCsvDetailsAreAccepted) {
  // Comments, blank lines, CRLF, spaces around fields, '+' signs, exponent notation and
  // columns in another order are all fine; an extra column is a warning.
  test::write_text(file("wheel.csv"),
                   "# wheel odometer\r\n"
                   "speed , t, note\r\n"
                   "\r\n"
                   " +10.5 , 0.0 , a\r\n"
                   "  # a comment inside\r\n"
                   "1.05e1,\t1e-1, b\r\n");
  Dataset read;
  const auto report = validate_dataset(dir_.str(), &read);
  EXPECT_TRUE(report.ok()) << test::dump(report);
  EXPECT_THAT(report.warnings,
              Contains(IssueAt("wheel.csv", 2, "note", "unknown column 'note' ignored")));
  ASSERT_EQ(read.wheel.size(), 2U);
  EXPECT_EQ(read.wheel[0].t, 0.0);
  EXPECT_EQ(read.wheel[0].speed, 10.5);
  EXPECT_EQ(read.wheel[1].t, 0.1);
  EXPECT_EQ(read.wheel[1].speed, 10.5);
}

TEST_F(DatasetValidation, NonPrintableBytesAreEscapedInMessages) {
  replace_line(file("compass.csv"), 2, std::string("0,\x01\x1b[31m"));
  EXPECT_THAT(validate().errors, Contains(IssueAt("compass.csv", 2, "yaw", "'\\x01\\x1b[31m'")));
}

}  // namespace
}  // namespace tagnav::io
