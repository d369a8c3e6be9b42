#include "tagnav/io/event_line.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tagnav::io {
namespace {

using ::testing::HasSubstr;

TEST(EventLine, ParsesEverySensor) {
  const auto imu = parse_event_line("imu,1.5,0.1,0.2,9.81,0,0,0.05");
  ASSERT_TRUE(imu.error.empty()) << imu.error;
  const auto& record = std::get<ImuRecord>(*imu.event);
  EXPECT_EQ(record.t, 1.5);
  EXPECT_EQ(record.accel.z(), 9.81);
  EXPECT_EQ(record.gyro.z(), 0.05);

  const auto rfid = parse_event_line(" rfid, 2.25, 3, 1042, -71.5 \r");
  ASSERT_TRUE(rfid.error.empty()) << rfid.error;
  const auto& r = std::get<RfidRecord>(*rfid.event);
  EXPECT_EQ(r.antenna, 3);
  EXPECT_EQ(r.tag_id, 1042u);
  EXPECT_EQ(r.rssi, -71.5);

  EXPECT_EQ(std::get<WheelRecord>(*parse_event_line("wheel,3,11.1").event).speed, 11.1);
  EXPECT_EQ(std::get<CompassRecord>(*parse_event_line("compass,3,-0.5").event).yaw, -0.5);
}

TEST(EventLine, BlankAndCommentLinesCarryNothing) {
  for (const char* line : {"", "   ", "# a comment", "\r"}) {
    const auto result = parse_event_line(line);
    EXPECT_FALSE(result.event.has_value()) << line;
    EXPECT_TRUE(result.error.empty()) << line;
  }
}

TEST(EventLine, ReportsWhatIsWrong) {
  EXPECT_THAT(parse_event_line("gps,1,2,3").error, HasSubstr("unknown sensor 'gps'"));
  EXPECT_THAT(parse_event_line("wheel,1").error, HasSubstr("needs 2 values"));
  EXPECT_THAT(parse_event_line("wheel,1,nan").error, HasSubstr("speed: not a finite number"));
  EXPECT_THAT(parse_event_line("wheel,1,inf").error, HasSubstr("speed"));
  EXPECT_THAT(parse_event_line("rfid,1,-1,5,-70").error, HasSubstr("antenna"));
  EXPECT_THAT(parse_event_line("rfid,1,0,x5,-70").error, HasSubstr("tag_id"));
  EXPECT_THAT(parse_event_line("imu,1,2,3,4,5,6,7,8,9,10").error, HasSubstr("needs 7 values"));
  EXPECT_FALSE(parse_event_line("wheel,1,2abc").event.has_value());
}

TEST(EventLine, FormatRoundTripsExactly) {
  const std::vector<Event> events = {
      ImuRecord{0.1, Eigen::Vector3d(0.1, -0.2, 9.806650000000001), Eigen::Vector3d(1e-5, 0, 0.3)},
      WheelRecord{0.30000000000000004, 12.5}, CompassRecord{1.0, -3.141592653589793},
      RfidRecord{2.0, 7, 18446744073709551615ULL, -88.25}};
  for (const auto& event : events) {
    const auto parsed = parse_event_line(format_event_line(event));
    ASSERT_TRUE(parsed.error.empty()) << parsed.error;
    EXPECT_EQ(format_event_line(*parsed.event), format_event_line(event));
    EXPECT_EQ(event_time(*parsed.event), event_time(event));
  }
}

}  // namespace
}  // namespace tagnav::io
