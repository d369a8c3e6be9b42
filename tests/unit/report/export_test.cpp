#include "tagnav/report/export.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <numbers>
#include <sstream>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::report {
namespace {

constexpr double kExact = 0.0;         // shortest round-trip formatting: bit-exact
constexpr double kYawTol = 1e-12;      // yaw through sin/cos of the half angle and atan2
constexpr double kGeodeticTol = 1e-6;  // m, GeographicLib round trip within a few km

std::vector<estimators::Estimate> sample_estimates() {
  std::vector<estimators::Estimate> estimates;
  for (int i = 0; i < 5; ++i) {
    estimators::Estimate e;
    e.t = 0.1 * i;
    e.position = Eigen::Vector3d(10.0 + i * 1.25, -3.0 + i * 0.5, 0.1 * i);
    e.has_yaw = i % 2 == 0;
    e.yaw = math::wrap_angle(3.0 + i);  // crosses +-pi
    e.lane = i % 3;
    e.lane_prob = 0.9;
    estimates.push_back(e);
  }
  return estimates;
}

TEST(TumExport, RoundTripsPositionsAndYaw) {
  const auto estimates = sample_estimates();
  const auto poses = tum_poses(estimates);
  std::stringstream file;
  write_tum(file, poses);
  const auto back = read_tum(file, "test.tum");
  ASSERT_EQ(back.size(), estimates.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_NEAR(back[i].t, estimates[i].t, kExact);
    EXPECT_NEAR((back[i].position - estimates[i].position).norm(), 0.0, kExact);
    if (estimates[i].has_yaw) {
      EXPECT_NEAR(math::angle_difference(back[i].yaw, estimates[i].yaw), 0.0, kYawTol);
    }
  }
}

TEST(TumExport, YawWithoutEstimateComesFromVelocityThenTrack) {
  std::vector<estimators::Estimate> estimates(2);
  estimates[0].position = Eigen::Vector3d(0, 0, 0);
  estimates[0].has_velocity = true;
  estimates[0].velocity = Eigen::Vector2d(0, 5);  // north
  estimates[1].t = 1;
  estimates[1].position = Eigen::Vector3d(-1, 0, 0);  // no velocity: heading of the track (west)
  const auto poses = tum_poses(estimates);
  EXPECT_NEAR(poses[0].yaw, std::numbers::pi / 2, kYawTol);
  EXPECT_NEAR(std::abs(poses[1].yaw), std::numbers::pi, kYawTol);
}

TEST(TumExport, RejectsMalformedRows) {
  std::istringstream bad("# header\n0 1 2 3 0 0 0 1\n1 2 3\n");
  try {
    (void)read_tum(bad, "bad.tum");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().line, 3u);
  }
}

TEST(GeoJsonExport, PointsMapBackToTheEnuPositions) {
  const geo::LocalFrame frame(35.6812, 139.7671, 40.0);
  const auto estimates = sample_estimates();
  std::stringstream out;
  write_geojson(out, estimates, frame, "togashi");
  const auto doc = nlohmann::json::parse(out.str());
  ASSERT_EQ(doc["type"], "FeatureCollection");
  const auto& features = doc["features"];
  ASSERT_EQ(features.size(), estimates.size() + 1);
  EXPECT_EQ(features[0]["geometry"]["type"], "LineString");
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const auto& c = features[i + 1]["geometry"]["coordinates"];
    const Eigen::Vector3d enu =
        frame.to_enu(Eigen::Vector3d(c[1].get<double>(), c[0].get<double>(), c[2].get<double>()));
    EXPECT_NEAR((enu - estimates[i].position).norm(), 0.0, kGeodeticTol);
    EXPECT_EQ(features[i + 1]["properties"]["lane"], estimates[i].lane);
  }
}

}  // namespace
}  // namespace tagnav::report
