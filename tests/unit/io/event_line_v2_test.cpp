// The format-v2 stream lines of `locate --follow` (range, gnss, odometry): parsing with the
// optional fields, exact round trips through format_event_line, and the same plausibility
// limits (and messages) as the dataset files.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "io_test_util.hpp"
#include "tagnav/io/event_line.hpp"
#include "tagnav/io/plausibility.hpp"

namespace tagnav::io {
namespace {

using ::testing::HasSubstr;

template <class Record>
Record parse_as(const char* line) {
  const auto parsed = parse_event_line(line);
  EXPECT_TRUE(parsed.error.empty()) << line << ": " << parsed.error;
  EXPECT_TRUE(parsed.event.has_value()) << line;
  return std::get<Record>(*parsed.event);
}

TEST(EventLineV2, ParsesRanges) {
  const auto stated = parse_as<RangeRecord>("range,1.5,0,42,3.25,0.1");
  EXPECT_EQ(stated.t, 1.5);
  EXPECT_EQ(stated.antenna, 0);
  EXPECT_EQ(stated.tag_id, 42U);
  EXPECT_EQ(stated.range_m, 3.25);
  EXPECT_EQ(stated.sigma_m, 0.1);
  // The sigma may be left out or empty: not stated (0).
  EXPECT_EQ(parse_as<RangeRecord>("range,1.5,0,42,3.25").sigma_m, 0.0);
  EXPECT_EQ(parse_as<RangeRecord>("range,1.5,0,42,3.25,").sigma_m, 0.0);
}

TEST(EventLineV2, ParsesGnssWithAndWithoutTheOptionalFields) {
  const auto full = parse_as<GnssRecord>("gnss,12,105.5,3.25,0.5,1.5,3,13.9,0.01");
  EXPECT_EQ(full.position, Eigen::Vector3d(105.5, 3.25, 0.5));
  EXPECT_EQ(full.sigma_h_m, 1.5);
  EXPECT_EQ(full.sigma_v_m, 3.0);
  EXPECT_EQ(full.speed_mps, 13.9);
  EXPECT_EQ(full.course_rad, 0.01);
  const auto bare = parse_as<GnssRecord>("gnss,12,105.5,3.25,,1.5,,,");  // a 2-D fix
  EXPECT_EQ(bare.position.z(), 0.0);
  EXPECT_EQ(bare.sigma_v_m, 0.0);
  EXPECT_FALSE(bare.speed_mps.has_value());
  EXPECT_FALSE(bare.course_rad.has_value());
}

TEST(EventLineV2, ParsesOdometry) {
  const auto r = parse_as<OdometryRecord>("odometry,0.02,1.003,-0.0105");
  EXPECT_EQ(r.t, 0.02);
  EXPECT_EQ(r.speed_mps, 1.003);
  EXPECT_EQ(r.yaw_rate_rad_s, -0.0105);
}

TEST(EventLineV2, ReportsWhatIsWrong) {
  EXPECT_THAT(parse_event_line("range,1,0,7").error, HasSubstr("needs 4 or 5 values"));
  EXPECT_THAT(parse_event_line("range,1,0,7,x").error, HasSubstr("range_m: not a finite number"));
  EXPECT_THAT(parse_event_line("range,1,0,7,2,nan").error, HasSubstr("range_sigma_m"));
  EXPECT_THAT(parse_event_line("range,1,-1,7,2").error, HasSubstr("antenna"));
  EXPECT_THAT(parse_event_line("gnss,1,2,3,1.5").error, HasSubstr("needs 8 values"));
  EXPECT_THAT(parse_event_line("gnss,1,,3,,1.5,,,").error, HasSubstr("x: not a finite number"));
  EXPECT_THAT(parse_event_line("gnss,1,2,3,,,,,").error, HasSubstr("sigma_h_m"));
  EXPECT_THAT(parse_event_line("gnss,1,2,3,,1.5,,fast,").error, HasSubstr("speed_mps"));
  EXPECT_THAT(parse_event_line("odometry,1,2").error, HasSubstr("needs 3 values"));
  EXPECT_THAT(parse_event_line("odometry,1,2,inf").error, HasSubstr("yaw_rate_rad_s"));
  EXPECT_THAT(parse_event_line("gps,1,2,3").error,
              HasSubstr("expected imu, wheel, compass, rfid, range, gnss or odometry"));
}

TEST(EventLineV2, FormatRoundTripsExactly) {
  const std::vector<Event> events = {
      RangeRecord{0.30000000000000004, 1, 18446744073709551615ULL, 1.0 / 3.0, 0.1},
      RangeRecord{1.0, 0, 7, 0.0, 0.0},
      GnssRecord{2.0, Eigen::Vector3d(1e-3, -2.5, 40.125), 1.5, 3.0, 13.9, -3.141592653589793},
      GnssRecord{3.0, Eigen::Vector3d(1.0, 2.0, 0.0), 0.02, 0.0, std::nullopt, std::nullopt},
      OdometryRecord{4.0, 1.0 / 7.0, -1e-5}};
  for (const auto& event : events) {
    const std::string line = format_event_line(event);
    const auto parsed = parse_event_line(line);
    ASSERT_TRUE(parsed.error.empty()) << line << ": " << parsed.error;
    EXPECT_EQ(format_event_line(*parsed.event), line);
    EXPECT_EQ(parsed.event->index(), event.index());
  }
}

// ----- plausibility: the stream refuses what validate refuses, with the same words ----------

DatasetMeta one_antenna_meta() {
  DatasetMeta meta;
  meta.antennas = {Eigen::Vector3d(0.0, 0.0, 0.3)};
  return meta;
}

site::TagDatabase one_anchor() {
  site::Tag tag;
  tag.id = 7;
  tag.position_enu = Eigen::Vector3d(5.0, 5.0, 2.5);
  return site::TagDatabase({tag});
}

TEST(PlausibilityV2, RefusesTheNewEventsLikeTheirFiles) {
  const DatasetMeta meta = one_antenna_meta();
  const site::TagDatabase tags = one_anchor();
  const PlausibilityContext context{&meta, &tags};
  struct Case {
    const char* line;
    const char* reason;
  };
  for (const Case& c :
       {Case{"range,1,1,7,3", "antenna not declared"}, Case{"range,1,0,8,3", "unknown tag id"},
        Case{"range,1,0,7,-0.5", "range_m outside the plausible range"},
        Case{"range,1,0,7,3,-1", "range_sigma_m outside the plausible range"},
        Case{"gnss,1,2,3,,0,,,", "sigma_h_m not > 0"},
        Case{"gnss,1,2e7,3,,1,,,", "x outside the plausible range"},
        Case{"gnss,1,2,3,,1,,-1,", "speed_mps outside the plausible range"},
        Case{"gnss,1,2,3,,1,,,90", "course_rad outside the plausible range"},
        Case{"odometry,1,1,40", "yaw_rate_rad_s outside the plausible range"},
        Case{"odometry,1,300,0", "speed_mps outside the plausible range"}}) {
    const auto parsed = parse_event_line(c.line);
    ASSERT_TRUE(parsed.event.has_value()) << c.line << ": " << parsed.error;
    const auto refusal = check_event(*parsed.event, context);
    ASSERT_TRUE(refusal.has_value()) << c.line;
    EXPECT_EQ(refusal->reason, c.reason) << c.line;
  }
  for (const char* line : {"range,1,0,7,3", "range,1,0,7,0,0.1", "gnss,1,2,3,,1.5,,,",
                           "gnss,1,2,3,4,1.5,3,0,0.5", "odometry,1,-1.5,0.3"}) {
    const auto parsed = parse_event_line(line);
    ASSERT_TRUE(parsed.event.has_value()) << line;
    EXPECT_FALSE(check_event(*parsed.event, context).has_value()) << line;
  }
}

TEST(PlausibilityV2, FileReaderGivesTheSameMessageAsTheStream) {
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), "format_version: 2\n");
  test::write_text(dir.file("odometry.csv"), "t,speed_mps,yaw_rate_rad_s\n0,1,40\n");
  const ValidationReport report = validate_dataset(dir.str());
  const DatasetMeta meta;
  const auto refusal = check_event(OdometryRecord{0.0, 1.0, 40.0}, {&meta, nullptr});
  ASSERT_TRUE(refusal.has_value());
  bool found = false;
  for (const Issue& issue : report.errors) {
    if (issue.where.field == "yaw_rate_rad_s") {
      found = true;
      EXPECT_EQ(issue.message, refusal->message);
    }
  }
  EXPECT_TRUE(found) << test::dump(report);
}

}  // namespace
}  // namespace tagnav::io
