// gnss_wgs84 lines of the live stream (`locate --follow`, io/event_line.hpp): the fix a line
// gives is exactly the record the same row of gnss.csv gives (one conversion, io/geodetic.hpp),
// it survives ENU -> WGS-84 text -> ENU, and a dataset without an origin refuses it.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <charconv>
#include <string>
#include <vector>

#include "io_test_util.hpp"
#include "tagnav/geo/local_frame.hpp"
#include "tagnav/io/event_line.hpp"

namespace tagnav::io {
namespace {

using test::ScratchDir;
using test::write_text;
using ::testing::HasSubstr;

// The WGS-84 rows of gnss.csv (t,lat,lon,h,sigma_h_m,sigma_v_m,speed_mps,course_rad), a 3-D
// fix, a 2-D fix and one with neither speed nor course; the lines are the same text.
constexpr std::array<const char*, 3> kRows = {
    "0,35.6813,139.7672,41.25,1.5,3,13.9,0.0012",
    "0.5,35.68135,139.76725,,2.5,,13.8,",
    "1,35.681236,139.767125,39.5,0.02,0.04,,",
};

DatasetMeta origin_meta() {
  DatasetMeta meta;
  meta.origin = GeodeticOrigin{35.681236, 139.767125, 40.0};
  return meta;
}

std::string shortest(double value) {
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), end);
}

TEST(EventLineGeodetic, EqualsTheFileReadersRecordBitForBit) {
  ScratchDir dir;
  Dataset d = test::example_v2_dataset();
  d.meta.origin = origin_meta().origin;
  write_dataset(d, dir.str());
  std::string csv = "t,lat,lon,h,sigma_h_m,sigma_v_m,speed_mps,course_rad\n";
  for (const char* row : kRows) csv += std::string(row) + "\n";
  write_text(dir.file("gnss.csv"), csv);
  Dataset read;
  const ValidationReport report = validate_dataset(dir.str(), &read);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  ASSERT_EQ(read.gnss.size(), kRows.size());

  const EventLineParser parser(&read.meta);
  for (std::size_t i = 0; i < kRows.size(); ++i) {
    const auto parsed = parser.parse(std::string("gnss_wgs84,") + kRows[i]);
    ASSERT_TRUE(parsed.error.empty()) << parsed.error;
    const auto& line = std::get<GnssRecord>(*parsed.event);
    const GnssRecord& file = read.gnss[i];
    EXPECT_EQ(line.t, file.t);
    // Exact: the same text, the same conversion.
    EXPECT_EQ(line.position, file.position) << kRows[i];
    EXPECT_EQ(line.sigma_h_m, file.sigma_h_m);
    EXPECT_EQ(line.sigma_v_m, file.sigma_v_m);
    EXPECT_EQ(line.speed_mps, file.speed_mps);
    EXPECT_EQ(line.course_rad, file.course_rad);
  }
  // The 2-D fix: converted at the origin's height, stored without a height.
  EXPECT_EQ(read.gnss[1].position.z(), 0.0);
  // The row at the origin's latitude and longitude, 0.5 m below it.
  constexpr double kTol = 1e-6;  // GeographicLib is exact to ~1e-9 m this close
  EXPECT_LT((read.gnss[2].position - Eigen::Vector3d(0.0, 0.0, -0.5)).norm(), kTol);
}

TEST(EventLineGeodetic, RoundTripsThroughWgs84Text) {
  const DatasetMeta meta = origin_meta();
  const geo::LocalFrame frame(meta.origin->latitude_deg, meta.origin->longitude_deg,
                              meta.origin->height_m);
  const EventLineParser parser(&meta);
  // ENU points up to 20 km out; the line carries their WGS-84 coordinates in shortest
  // round-trip text, so only the conversion's own error remains.
  const std::vector<Eigen::Vector3d> points = {
      {0.0, 0.0, 0.0}, {105.2, 3.1, -2.0}, {-19876.5, 14321.25, 35.0}, {2.5e3, -1.8e4, 0.4}};
  constexpr double kTol = 1e-8;  // LocalCartesian's round trip is ~1e-9 m within tens of km
  for (const auto& p : points) {
    const Eigen::Vector3d llh = frame.to_geodetic(p);
    const std::string line = "gnss_wgs84,7.5," + shortest(llh.x()) + "," + shortest(llh.y()) + "," +
                             shortest(llh.z()) + ",1.5,3,,";
    const auto parsed = parser.parse(line);
    ASSERT_TRUE(parsed.error.empty()) << line << ": " << parsed.error;
    const auto& record = std::get<GnssRecord>(*parsed.event);
    EXPECT_LT((record.position - p).norm(), kTol) << line;
    // format_event_line writes the ENU gnss line, which parses back to the same record.
    const auto again = parse_event_line(format_event_line(record));
    ASSERT_TRUE(again.error.empty()) << again.error;
    EXPECT_EQ(std::get<GnssRecord>(*again.event).position, record.position);
  }
}

TEST(EventLineGeodetic, RefusedWithoutAnOriginAndOutOfRange) {
  const char* line = "gnss_wgs84,1,35.68,139.76,,1.5,,,";
  EXPECT_THAT(parse_event_line(line).error, HasSubstr("gnss_wgs84 needs the dataset's geodetic "
                                                      "origin (dataset.yaml `origin:`)"));
  const DatasetMeta no_origin;
  EXPECT_THAT(EventLineParser(&no_origin).parse(line).error,
              HasSubstr("(this dataset has no origin)"));
  EXPECT_THAT(EventLineParser(nullptr).parse(line).error, HasSubstr("geodetic origin"));
  DatasetMeta bad_origin;
  bad_origin.origin = GeodeticOrigin{95.0, 0.0, 0.0};
  EXPECT_THAT(EventLineParser(&bad_origin).parse(line).error, HasSubstr("gnss_wgs84: origin: "));

  const DatasetMeta meta = origin_meta();
  const EventLineParser parser(&meta);
  EXPECT_THAT(parser.parse("gnss_wgs84,1,91,139.76,,1.5,,,").error,
              HasSubstr("lat: 91 outside the valid range [-90, 90] deg"));
  EXPECT_THAT(parser.parse("gnss_wgs84,1,35.68,-181,,1.5,,,").error,
              HasSubstr("lon: -181 outside the valid range [-180, 180] deg"));
  EXPECT_THAT(parser.parse("gnss_wgs84,1,35.68,139.76,2e5,1.5,3,,").error,
              HasSubstr("h: 2e+05 outside the plausible range [-1e+05, 1e+05] m"));
  EXPECT_THAT(parser.parse("gnss_wgs84,1,35.68,139.76,,1.5,,").error,
              HasSubstr("'gnss_wgs84' needs 8 values (t,lat,lon,h,"));
  EXPECT_THAT(parser.parse("gnss_wgs84,1,north,139.76,,1.5,,,").error,
              HasSubstr("lat: not a finite number: 'north'"));
  // The antipode is ~12,700 km from the origin: outside the site, as in gnss.csv.
  EXPECT_THAT(parser.parse("gnss_wgs84,1,-35.68,-40.23,,1.5,,,").error,
              HasSubstr("lat: position more than"));
  // ENU gnss lines need no origin.
  EXPECT_TRUE(parse_event_line("gnss,1,2,3,,1.5,,,").error.empty());
}

}  // namespace
}  // namespace tagnav::io
