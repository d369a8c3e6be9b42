// The plausibility limits shared by files and live input (issue 15 "Why" 1, 2, 5, 6).
#include "tagnav/io/plausibility.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <sstream>
#include <string>

#include "io_test_util.hpp"
#include "tagnav/io/event_line.hpp"

namespace tagnav::io {
namespace {

using ::testing::HasSubstr;

DatasetMeta two_antenna_meta() {
  DatasetMeta meta;
  meta.antennas = {Eigen::Vector3d(1.5, 0.8, 1.2), Eigen::Vector3d(-1.5, -0.8, 1.2)};
  meta.rssi_min = -110.0;
  meta.rssi_max = -20.0;
  return meta;
}

site::TagDatabase one_tag() {
  site::Tag tag;
  tag.id = 7;
  tag.position_enu = Eigen::Vector3d(0.0, -3.5, 0.0);
  return site::TagDatabase({tag});
}

Event parse(const char* line) {
  const auto parsed = parse_event_line(line);
  EXPECT_TRUE(parsed.error.empty()) << parsed.error;
  return *parsed.event;
}

TEST(Plausibility, RefusesTheValuesOfIssue15) {
  const DatasetMeta meta = two_antenna_meta();
  const site::TagDatabase tags = one_tag();
  const PlausibilityContext context{&meta, &tags};
  struct Case {
    const char* line;
    const char* reason;
  };
  for (const Case& c :
       {Case{"imu,31.0002,1e6,0,9.8,0,0,0", "ax outside the plausible range"},
        Case{"imu,1,0,0,9.8,1e300,0,0", "gx outside the plausible range"},
        Case{"rfid,1,0,7,50", "rssi outside the declared RSSI range"},
        Case{"rfid,1,0,7,-115", "rssi outside the declared RSSI range"},
        Case{"rfid,1,2,7,-60", "antenna not declared"}, Case{"rfid,1,0,8,-60", "unknown tag id"},
        Case{"compass,1,100", "yaw outside the plausible range"},
        Case{"wheel,1,300", "speed outside the plausible range"},
        Case{"wheel,2e10,3", "t outside the plausible range"}}) {
    const auto refusal = check_event(parse(c.line), context);
    ASSERT_TRUE(refusal.has_value()) << c.line;
    EXPECT_EQ(refusal->reason, c.reason) << c.line;
  }
  for (const char* line :
       {"imu,1,0.1,0.2,9.8,0,0,0.3", "rfid,1,1,7,-60", "compass,1,-3.1", "wheel,1,27.7"}) {
    EXPECT_FALSE(check_event(parse(line), context).has_value()) << line;
  }
}

TEST(Plausibility, NonFiniteValuesBuiltInCodeAreRefused) {
  const DatasetMeta meta = two_antenna_meta();
  ImuRecord imu;
  imu.gyro.z() = std::numeric_limits<double>::quiet_NaN();
  const auto refusal = check_event(imu, {&meta, nullptr});
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->reason, "gz not finite");
}

TEST(Plausibility, FileReaderGivesTheSameMessageAsTheStream) {
  // One set of limits: a gyro of 36 rad/s is refused by validate (files) with the text the
  // stream guard prints.
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), "format_version: 1\n");
  test::write_text(dir.file("imu.csv"), "t,ax,ay,az,gx,gy,gz\n0,0,0,9.8,36,0,0\n");
  const ValidationReport report = validate_dataset(dir.str());
  const DatasetMeta meta;
  const auto refusal = check_event(parse("imu,0,0,0,9.8,36,0,0"), {&meta, nullptr});
  ASSERT_TRUE(refusal.has_value());
  bool found = false;
  for (const Issue& issue : report.errors) {
    if (issue.where.field == "gx") {
      found = true;
      EXPECT_EQ(issue.message, refusal->message);
    }
  }
  EXPECT_TRUE(found) << "validate did not refuse gx = 36";
}

TEST(Plausibility, ValidateRefusesARoadEveryMethodRefuses) {
  // issue 15 "Why" 6: a centreline turning by 90 degrees at one vertex passed validate, then
  // every method refused it (geo::Road).
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"),
                   "format_version: 1\nroad:\n  centreline: [[0, 0, 0], [10, 0, 0], [10, 10, 0]]\n"
                   "  lane_widths_m: [3.5]\n");
  const ValidationReport report = validate_dataset(dir.str());
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.errors.front().where.field, "road.centreline[1]");
  EXPECT_THAT(report.errors.front().message, HasSubstr("turns by 90 degrees or more"));
  EXPECT_GT(report.errors.front().where.line, 0u);
}

TEST(StreamGuard, RefusesAFutureTimestampWithoutAdoptingIt) {
  const DatasetMeta meta = two_antenna_meta();
  StreamGuard guard({&meta, nullptr});
  EXPECT_FALSE(guard.admit(parse("wheel,31.0,8")).has_value());
  const auto jump = guard.admit(parse("wheel,9000000000,8.0"));
  ASSERT_TRUE(jump.has_value());
  EXPECT_EQ(jump->reason, "time jump beyond --max-time-jump");
  EXPECT_EQ(guard.last_time(), 31.0);  // the clock stays where it was
  EXPECT_FALSE(guard.admit(parse("wheel,31.01,8")).has_value());
  const auto back = guard.admit(parse("wheel,30,8"));
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->reason, "timestamp goes back in time");
  EXPECT_FALSE(guard.admit(parse("wheel,31.01,8")).has_value());  // equal time is in order
}

TEST(StreamGuard, JumpLimitIsAnOption) {
  const DatasetMeta meta = two_antenna_meta();
  StreamGuardOptions options;
  options.max_time_jump_s = 0.5;
  StreamGuard guard({&meta, nullptr}, options);
  EXPECT_FALSE(guard.admit(parse("wheel,1,8")).has_value());
  EXPECT_FALSE(guard.admit(parse("wheel,1.5,8")).has_value());
  EXPECT_TRUE(guard.admit(parse("wheel,2.1,8")).has_value());
  options.max_time_jump_s = 0.0;
  EXPECT_THROW(options.validate(), Error);
  options.max_time_jump_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(options.validate(), Error);
}

TEST(EventLineReader, KeepsAtMostTheLimitOfAnOverLongLine) {
  std::istringstream in(std::string(300000, 'x') + "\nwheel,1,2\nwheel,1.5,2");
  std::string line;
  std::size_t skipped = 0;
  EXPECT_EQ(read_event_line(in, line, skipped), LineStatus::kTooLong);
  EXPECT_EQ(line.size(), kMaxEventLineBytes);
  EXPECT_EQ(line.size() + skipped, 300000u);
  EXPECT_EQ(read_event_line(in, line, skipped), LineStatus::kLine);
  EXPECT_EQ(line, "wheel,1,2");
  EXPECT_EQ(read_event_line(in, line, skipped), LineStatus::kUnterminated);
  EXPECT_EQ(line, "wheel,1.5,2");
  EXPECT_EQ(read_event_line(in, line, skipped), LineStatus::kEnd);
}

// The reader's definition, one character at a time (what read_event_line did before it used
// istream::getline): the reference for the boundary cases below.
LineStatus reference_read(std::istream& in, std::string& line, std::size_t& skipped,
                          std::size_t max_bytes) {
  line.clear();
  skipped = 0;
  bool any = false;
  while (true) {
    const int c = in.rdbuf()->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      if (!any) return LineStatus::kEnd;
      return skipped > 0 ? LineStatus::kTooLong : LineStatus::kUnterminated;
    }
    any = true;
    if (c == '\n') return skipped > 0 ? LineStatus::kTooLong : LineStatus::kLine;
    if (line.size() < max_bytes) {
      line += static_cast<char>(c);
    } else {
      ++skipped;
    }
  }
}

TEST(EventLineReader, EqualsTheCharacterByCharacterDefinitionAtEveryBoundary) {
  // Lines of 0 .. limit + 2 bytes (NUL and other bytes included), with and without a final
  // newline, for limits 0, 1, 2 and 5: status, kept bytes and skipped count as the reference.
  std::uint32_t state = 12345;
  const auto next = [&] { return state = state * 1664525U + 1013904223U; };
  for (const std::size_t limit : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{5}}) {
    for (int trial = 0; trial < 200; ++trial) {
      std::string text;
      const int lines = 1 + static_cast<int>(next() % 4);
      for (int l = 0; l < lines; ++l) {
        const std::size_t length = next() % (limit + 3);
        for (std::size_t i = 0; i < length; ++i) {
          const char bytes[] = {'a', ',', '\0', '\r', '\xff', '9'};
          text += bytes[next() % sizeof(bytes)];
        }
        if (l + 1 < lines || next() % 2 == 0) text += '\n';
      }
      std::istringstream in(text), reference(text);
      std::string line, expected_line;
      std::size_t skipped = 0, expected_skipped = 0;
      for (int call = 0; call < lines + 2; ++call) {
        const LineStatus expected =
            reference_read(reference, expected_line, expected_skipped, limit);
        const LineStatus status = read_event_line(in, line, skipped, limit);
        ASSERT_EQ(status, expected)
            << "limit " << limit << ", trial " << trial << ", call " << call;
        ASSERT_EQ(line, expected_line) << "limit " << limit << ", trial " << trial;
        ASSERT_EQ(skipped, expected_skipped) << "limit " << limit << ", trial " << trial;
        if (expected == LineStatus::kEnd) break;
      }
    }
  }
}

TEST(EventLine, EchoedTokensAreCut) {
  const std::string junk(100000, 'z');
  const auto result = parse_event_line("wheel,1," + junk);
  EXPECT_THAT(result.error, HasSubstr("'" + std::string(kMaxEchoedTokenChars, 'z') + "...'"));
  EXPECT_LT(result.error.size(), 200u);
  EXPECT_LT(parse_event_line(junk).error.size(), 200u);  // unknown sensor
  EXPECT_EQ(echo_token("a\x01"), "a\\x01");
}

}  // namespace
}  // namespace tagnav::io
