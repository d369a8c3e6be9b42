// CSV input edge cases of issue 15 (items 3 and 7) on the dataset reader: a file cut before
// its final newline is refused with file:line, a UTF-8 byte-order mark before the header is
// skipped, a leading '+' is a number, and a number beyond a double's range is reported as out
// of range (not as a malformed number).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io {
namespace {

using test::IssueAt;
using test::read_text;
using test::replace_line;
using test::write_text;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;

class CsvInput : public test::DatasetOnDisk {
 protected:
  [[nodiscard]] std::size_t lines(const std::string& name) const {
    const std::string text = read_text(file(name));
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  }
};

// GIVEN wheel.csv cut inside its last field (no final newline) WHEN validated THEN the cut row
// is an error naming the file and its line, instead of a silently shortened value.
TEST_F(CsvInput, FileCutBeforeTheFinalNewlineIsRefusedWithItsLine) {
  std::string text = read_text(file("wheel.csv"));
  const std::size_t last_line = lines("wheel.csv");
  ASSERT_EQ(text.back(), '\n');
  text.resize(text.size() - 3);  // the newline and two characters of the last speed
  write_text(file("wheel.csv"), text);
  const auto report = validate();
  EXPECT_FALSE(report.ok());
  EXPECT_THAT(report.errors, Contains(IssueAt("wheel.csv", last_line, "", "truncated")))
      << test::dump(report);
  EXPECT_THROW((void)read_dataset(dir_.str()), Error);
}

// A short last row (cut inside an earlier field) is refused too, with the field count.
TEST_F(CsvInput, ShortLastRowIsRefused) {
  std::string text = read_text(file("imu.csv"));
  const std::size_t last_line = lines("imu.csv");
  const std::size_t cut = text.rfind(',', text.size() - 2);
  text.resize(cut);
  text += "\n";
  write_text(file("imu.csv"), text);
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("imu.csv", last_line, "", "expected 7 fields")))
      << test::dump(report);
}

TEST_F(CsvInput, CompleteFileEndingWithNewlineHasNoTruncationError) {
  const auto report = validate();
  for (const auto& issue : report.errors) EXPECT_THAT(issue.message, Not(HasSubstr("truncated")));
  EXPECT_TRUE(report.ok());
}

// GIVEN a spreadsheet export with a UTF-8 BOM before the header THEN the header is read as if
// the BOM were not there (no "unknown column" with an invisible character) and the rows load.
TEST_F(CsvInput, Utf8ByteOrderMarkBeforeTheHeaderIsSkipped) {
  const Dataset before = read_dataset(dir_.str());
  write_text(file("compass.csv"), "\xEF\xBB\xBF" + read_text(file("compass.csv")));
  const auto report = validate();
  EXPECT_TRUE(report.ok()) << test::dump(report);
  EXPECT_TRUE(report.warnings.empty()) << test::dump(report.warnings);
  const Dataset after = read_dataset(dir_.str());
  ASSERT_EQ(after.compass.size(), before.compass.size());
  EXPECT_EQ(after.compass.front().yaw, before.compass.front().yaw);
}

TEST_F(CsvInput, LeadingPlusIsANumber) {
  replace_line(file("wheel.csv"), 2, "0.005,+1.5");
  const auto report = validate();
  EXPECT_TRUE(report.ok()) << test::dump(report);
  EXPECT_EQ(read_dataset(dir_.str()).wheel.front().speed, 1.5);
}

TEST_F(CsvInput, NumberBeyondADoubleIsOutOfRangeNotMalformed) {
  replace_line(file("wheel.csv"), 2, "0.005,1e400");
  const auto report = validate();
  EXPECT_THAT(report.errors, Contains(IssueAt("wheel.csv", 2, "speed", "'1e400' is out of range")))
      << test::dump(report);
  for (const auto& issue : report.errors) {
    EXPECT_THAT(issue.message, Not(HasSubstr("bad number"))) << issue.to_string();
  }
}

}  // namespace
}  // namespace tagnav::io
