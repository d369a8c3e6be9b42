// Calibration sample files read through the library's one CSV/number reader
// (tagnav/io/text_fields.hpp): the line and field rules of the dataset files hold here too.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "ranging_test_data.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::ranging {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
const auto first_error = testing::first_samples_error;

TEST(SamplesCsv, CrLfBlanksPlusAndALastLineWithoutNewline) {
  std::istringstream in("distance , rssi ,tag_id\r\n1,-40,+3\r\n\r\n 2 ,\t-45 ,4\r\n3,-50,5");
  const SampleSet set = read_samples_csv(in, "s.csv");
  ASSERT_EQ(set.samples.size(), 3u);
  EXPECT_EQ(set.samples[0].tag_id, 3u);
  EXPECT_EQ(set.samples[1].distance, 2.0);
  EXPECT_EQ(set.samples[1].rssi, -45.0);
  EXPECT_EQ(set.samples[1].line, 4u);
  EXPECT_EQ(set.samples[2].rssi, -50.0);
}

TEST(SamplesCsv, FieldCountIsCheckedBeforeTheFields) {
  EXPECT_THAT(first_error("distance,rssi\n1,x,7\n"),
              AllOf(HasSubstr("s.csv:2"), HasSubstr("expected 2 comma-separated fields, found 3")));
}

TEST(SamplesCsv, TheFirstBadLineIsReported) {
  // A non-finite value is refused where it is read, before a later malformed line.
  EXPECT_THAT(first_error("distance,rssi\n1,-40\n2,inf\n3,x\n4,-50\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("rssi"), HasSubstr("not a finite number")));
  EXPECT_THAT(first_error("distance,rssi\n1,-40\n2,\n"),
              AllOf(HasSubstr("s.csv:3"), HasSubstr("expected a number, found ''")));
  EXPECT_THAT(first_error("distance,rssi,tag_id\n1,-40,-2\n"),
              AllOf(HasSubstr("s.csv:2"), HasSubstr("tag_id"),
                    HasSubstr("expected a non-negative integer, found '-2'")));
}

}  // namespace
}  // namespace tagnav::ranging
