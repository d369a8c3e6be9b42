// estimates.csv writer/reader: exact round trip, empty fields for absent values, and errors
// that name file, line and column.
#include "tagnav/eval/estimates_io.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "tagnav/core/error.hpp"

namespace tagnav::eval {
namespace {

using estimators::Estimate;

std::vector<Estimate> sample() {
  Estimate full;
  full.t = 1.0 / 3.0;
  full.position = Eigen::Vector3d(12.345678901234567, -0.1, 1e-300);
  full.has_velocity = true;
  full.velocity = Eigen::Vector2d(9.75, -0.0625);
  full.has_yaw = true;
  full.yaw = -3.141592653589793;
  full.has_covariance = true;
  full.covariance << 0.25, 0.01, 0.01, 0.5;
  full.lane = 2;
  full.lane_prob = 0.875;
  full.signals_used = 33;
  Estimate bare;
  bare.t = 2.0;
  bare.position = Eigen::Vector3d(1, 2, 3);
  return {full, bare};
}

TEST(EstimatesCsv, RoundTripIsExactAndAbsentValuesAreEmpty) {
  std::ostringstream out;
  write_estimates_csv(out, sample());
  const std::string text = out.str();
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t,x,y,z,vx,vy,yaw,cov_xx,cov_xy,cov_yy,lane,lane_prob,signals_used");
  EXPECT_NE(text.find("\n2,1,2,3,,,,,,,,,0\n"), std::string::npos) << text;
  std::istringstream in(text);
  const std::vector<Estimate> back = read_estimates_csv(in, "est.csv");
  ASSERT_EQ(back.size(), 2u);
  const std::vector<Estimate> expected = sample();
  const Estimate& full = expected[0];
  EXPECT_EQ(back[0].t, full.t);  // shortest round-trip formatting: bit-exact
  EXPECT_EQ(back[0].position, full.position);
  EXPECT_TRUE(back[0].has_velocity);
  EXPECT_EQ(back[0].velocity, full.velocity);
  EXPECT_EQ(back[0].yaw, full.yaw);
  EXPECT_TRUE(back[0].has_covariance);
  EXPECT_EQ(back[0].covariance, full.covariance);
  EXPECT_EQ(back[0].lane, 2);
  EXPECT_EQ(back[0].lane_prob, 0.875);
  EXPECT_EQ(back[0].signals_used, 33);
  EXPECT_FALSE(back[1].has_velocity);
  EXPECT_FALSE(back[1].has_yaw);
  EXPECT_FALSE(back[1].has_covariance);
  EXPECT_EQ(back[1].lane, -1);
  // Same input, same bytes.
  std::ostringstream again;
  write_estimates_csv(again, back);
  EXPECT_EQ(again.str(), text);
}

TEST(EstimatesCsv, CommentsExtraColumnsAndMinimalHeaderAreAccepted) {
  std::istringstream in(
      "# written by some other tool\n"
      "t, x, y, method_score\n"
      "\n"
      "0.5, 1, 2, 99\n"
      "1.5, 3, 4, 98\n");
  const std::vector<Estimate> estimates = read_estimates_csv(in, "other.csv");
  ASSERT_EQ(estimates.size(), 2u);
  EXPECT_EQ(estimates[1].position, Eigen::Vector3d(3, 4, 0));
}

void expect_error(const std::string& text, std::size_t line, const std::string& field) {
  std::istringstream in(text);
  try {
    (void)read_estimates_csv(in, "bad.csv");
    FAIL() << "accepted:\n" << text;
  } catch (const Error& error) {
    EXPECT_EQ(error.where().file, "bad.csv");
    EXPECT_EQ(error.where().line, line) << error.what();
    EXPECT_EQ(error.where().field, field) << error.what();
  }
}

TEST(EstimatesCsv, MalformedInputNamesFileLineAndColumn) {
  const std::string header = "t,x,y,z,vx,vy,yaw,cov_xx,cov_xy,cov_yy,lane,lane_prob,signals_used\n";
  expect_error(header + "1,2,3,4,,,,,,,,,0\n1,2,abc,4,,,,,,,,,0\n", 3, "y");
  expect_error(header + "1,2,3,nan,,,,,,,,,0\n", 2, "z");
  expect_error(header + "1,2,3,4,5,,,,,,,,0\n", 2, "vy");
  expect_error(header + "1,2,3,4,,,,1,,,,,0\n", 2, "cov_xx");
  expect_error(header + "1,2,3,4,,,,1,2,1,,,0\n", 2, "cov_xx");  // not PSD
  expect_error(header + "1,2,3,4,,,,,,,1,1.5,0\n", 2, "lane_prob");
  expect_error(header + "1,2,3,4,,,,,,,x,,0\n", 2, "lane");
  expect_error(header + "2,2,3,4,,,,,,,,,0\n1,2,3,4,,,,,,,,,0\n", 3, "t");
  expect_error(header + "1,2,3\n", 2, "");
  expect_error("t,x,z\n1,2,3\n", 1, "y");
  expect_error("# only a comment\n", 1, "");
  expect_error(header + ",2,3,4,,,,,,,,,0\n", 2, "t");
}

}  // namespace
}  // namespace tagnav::eval
