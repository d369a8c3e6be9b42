#include "tagnav/core/error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tagnav {
namespace {

using ::testing::HasSubstr;

TEST(Issue, FormatsFileLineFieldAndMessage) {
  const Issue issue{{"imu.csv", 12, "ax"}, "not a number: 'abc'"};
  EXPECT_EQ(issue.to_string(), "imu.csv:12: ax: not a number: 'abc'");
}

TEST(Issue, OmitsUnknownParts) {
  EXPECT_EQ((Issue{{"", 0, ""}, "boom"}).to_string(), "boom");
  EXPECT_EQ((Issue{{"a.yaml", 0, ""}, "boom"}).to_string(), "a.yaml: boom");
}

TEST(Error, CarriesAllIssuesAndSummarisesTheFirst) {
  const Error error(std::vector<Issue>{{{"rfid.csv", 3, "tag_id"}, "unknown tag 7"},
                                       {{"rfid.csv", 9, "t"}, "time goes backwards"}});
  ASSERT_EQ(error.issues().size(), 2u);
  EXPECT_EQ(error.where().line, 3u);
  EXPECT_THAT(error.what(), HasSubstr("rfid.csv:3: tag_id: unknown tag 7"));
  EXPECT_THAT(error.what(), HasSubstr("and 1 more"));
}

TEST(Check, ThrowsInternalErrorWithConditionText) {
  try {
    TAGNAV_CHECK(1 + 1 == 3, "arithmetic");
    FAIL() << "TAGNAV_CHECK did not throw";
  } catch (const InternalError& e) {
    EXPECT_THAT(e.what(), HasSubstr("1 + 1 == 3"));
    EXPECT_THAT(e.what(), HasSubstr("arithmetic"));
  }
}

}  // namespace
}  // namespace tagnav
