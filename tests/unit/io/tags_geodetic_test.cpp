// tags.csv given as lat,lon,h is converted to ENU about the dataset origin with
// GeographicLib (geo::LocalFrame).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "io_test_util.hpp"
#include "tagnav/geo/local_frame.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io {
namespace {

// LocalCartesian round-trip accuracy within tens of km is ~1e-9 m (local_frame.hpp); the
// decimal text of lat/lon with 10 decimals adds < 1e-5 m, so compare to 1e-6 m of the
// same conversion and to 1e-9 m for the exact cases.
constexpr double kSameConversionTol_m = 1e-9;
constexpr double kExactCaseTol_m = 1e-9;

const char* const kYaml =
    "format_version: 1\n"
    "origin: {latitude_deg: 35.681236, longitude_deg: 139.767125, height_m: 40}\n";

TEST(TagsGeodetic, ConvertedWithTheDatasetOrigin) {
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), kYaml);
  test::write_text(dir.file("tags.csv"),
                   "tag_id,lat,lon,h,boundary\n"
                   "1,35.681236,139.767125,40,0\n"    // the origin itself
                   "2,35.681236,139.767125,52.5,0\n"  // straight up
                   "3,35.6821,139.7682,41.25,1\n");
  Dataset d;
  const ValidationReport report = validate_dataset(dir.str(), &d);
  ASSERT_TRUE(report.ok()) << test::dump(report);
  ASSERT_EQ(d.tags.size(), 3U);

  const site::Tag* origin_tag = d.tags.find(1);
  ASSERT_NE(origin_tag, nullptr);
  EXPECT_NEAR(origin_tag->position_enu.norm(), 0.0, kExactCaseTol_m);
  const site::Tag* up = d.tags.find(2);
  ASSERT_NE(up, nullptr);
  EXPECT_NEAR(up->position_enu.x(), 0.0, kExactCaseTol_m);
  EXPECT_NEAR(up->position_enu.y(), 0.0, kExactCaseTol_m);
  EXPECT_NEAR(up->position_enu.z(), 12.5, kExactCaseTol_m);

  const geo::LocalFrame frame(35.681236, 139.767125, 40.0);
  const Eigen::Vector3d expected = frame.to_enu(Eigen::Vector3d(35.6821, 139.7682, 41.25));
  const site::Tag* third = d.tags.find(3);
  ASSERT_NE(third, nullptr);
  EXPECT_NEAR((third->position_enu - expected).norm(), 0.0, kSameConversionTol_m);
  // Sanity on the magnitude: ~0.000864 deg north is ~96 m, ~0.001075 deg east ~97 m here.
  EXPECT_GT(third->position_enu.x(), 90.0);
  EXPECT_LT(third->position_enu.x(), 105.0);
  EXPECT_GT(third->position_enu.y(), 90.0);
  EXPECT_LT(third->position_enu.y(), 105.0);
  EXPECT_EQ(third->boundary, 1);
}

TEST(TagsGeodetic, WrittenBackAsEnu) {
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), kYaml);
  test::write_text(dir.file("tags.csv"), "tag_id,lat,lon,h\n5,35.6821,139.7682,41.25\n");
  const Dataset d = read_dataset(dir.str());
  test::ScratchDir out;
  write_dataset(d, out.str());
  EXPECT_THAT(test::read_text(out.file("tags.csv")), ::testing::StartsWith("tag_id,x,y,z\n5,"));
  const Dataset again = read_dataset(out.str());
  ASSERT_EQ(again.tags.size(), 1U);
  EXPECT_EQ(again.tags.tags()[0].position_enu, d.tags.tags()[0].position_enu);
}

TEST(TagsGeodetic, LatitudeOutOfRange) {
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), kYaml);
  test::write_text(dir.file("tags.csv"), "tag_id,lat,lon,h\n5,135.6,139.7,0\n");
  const ValidationReport report = validate_dataset(dir.str());
  EXPECT_THAT(report.errors, ::testing::Contains(test::IssueAt(
                                 "tags.csv", 2, "lat", "outside the valid range [-90, 90] deg")));
}

}  // namespace
}  // namespace tagnav::io
