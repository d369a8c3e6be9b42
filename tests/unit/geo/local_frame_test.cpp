#include "tagnav/geo/local_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include "tagnav/core/error.hpp"

namespace tagnav::geo {
namespace {

// WGS-84 (NIMA TR8350.2).
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;
constexpr double kE2 = kF * (2.0 - kF);
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kArcSecondRad = kDegToRad / 3600.0;

// ECEF coordinates near 6.4e6 m carry ~1e-9 m of double round-off; the ENU differences of
// two such vectors and a rotation keep it below 1e-8 m.
constexpr double kEcefRoundOffM = 1e-8;
// The brief's requirement for the geodetic <-> ENU round trip within 10 km of the origin.
constexpr double kRoundTripM = 1e-6;

// Independent closed form: geodetic -> ECEF -> ENU about (lat0, lon0, h0).
Eigen::Vector3d reference_enu(double lat0_deg, double lon0_deg, double h0,
                              const Eigen::Vector3d& llh) {
  auto ecef = [](double lat_deg, double lon_deg, double h) {
    const double lat = lat_deg * kDegToRad, lon = lon_deg * kDegToRad;
    const double n =
        kA / std::sqrt(1.0 - kE2 * std::sin(lat) * std::sin(lat));  // prime vertical radius
    return Eigen::Vector3d((n + h) * std::cos(lat) * std::cos(lon),
                           (n + h) * std::cos(lat) * std::sin(lon),
                           (n * (1.0 - kE2) + h) * std::sin(lat));
  };
  const Eigen::Vector3d d = ecef(llh.x(), llh.y(), llh.z()) - ecef(lat0_deg, lon0_deg, h0);
  const double lat = lat0_deg * kDegToRad, lon = lon0_deg * kDegToRad;
  const Eigen::Vector3d east(-std::sin(lon), std::cos(lon), 0.0);
  const Eigen::Vector3d north(-std::sin(lat) * std::cos(lon), -std::sin(lat) * std::sin(lon),
                              std::cos(lat));
  const Eigen::Vector3d up(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon),
                           std::sin(lat));
  return {east.dot(d), north.dot(d), up.dot(d)};
}

TEST(LocalFrame, OriginMapsToZero) {
  const LocalFrame frame(35.3, 139.6, 40.0);
  EXPECT_LT(frame.to_enu(Eigen::Vector3d(35.3, 139.6, 40.0)).norm(), kEcefRoundOffM);
  const Eigen::Vector3d llh = frame.to_geodetic(Eigen::Vector3d::Zero());
  EXPECT_NEAR(llh.x(), 35.3, 1e-12);
  EXPECT_NEAR(llh.y(), 139.6, 1e-12);
  EXPECT_NEAR(llh.z(), 40.0, kEcefRoundOffM);
}

TEST(LocalFrame, OneArcSecondOfLatitudeAtTheEquatorIsTheMeridianArc) {
  const LocalFrame frame(0.0, 0.0, 0.0);
  const Eigen::Vector3d enu = frame.to_enu(Eigen::Vector3d(1.0 / 3600.0, 0.0, 0.0));
  // Meridian radius of curvature at the equator M(0) = a (1 - e^2) = 6 335 439.327 m, so one
  // arc-second is M(0) * 4.8481e-6 rad = 30.7151 m (a sphere of 6371 km would give 30.887 m).
  // M is stationary at the equator, so the arc and the ENU north component agree to
  // O(M dphi^3) ~ 1e-15 m; the point sits below the tangent plane by ~ s^2 / (2 N) = 7.4e-5 m.
  const double meridian_radius = kA * (1.0 - kE2);
  EXPECT_NEAR(meridian_radius, 6335439.327, 1e-3);
  EXPECT_NEAR(enu.y(), meridian_radius * kArcSecondRad, kEcefRoundOffM);
  EXPECT_NEAR(enu.y(), 30.7151, 1e-4);
  EXPECT_NEAR(enu.x(), 0.0, kEcefRoundOffM);
  // Exact: north = (1 - e^2) N sin(dphi), up = N cos(dphi) - a with N the prime vertical radius.
  const double n = kA / std::sqrt(1.0 - kE2 * std::pow(std::sin(kArcSecondRad), 2));
  EXPECT_NEAR(enu.y(), (1.0 - kE2) * n * std::sin(kArcSecondRad), kEcefRoundOffM);
  EXPECT_NEAR(enu.z(), n * std::cos(kArcSecondRad) - kA, kEcefRoundOffM);
  EXPECT_LT(enu.z(), -7e-5);
}

TEST(LocalFrame, MatchesTheClosedFormEcefRotationWithinTenKilometres) {
  const double lat0 = 35.2569, lon0 = 139.5961, h0 = 12.0;  // near T's Hayama campus
  const LocalFrame frame(lat0, lon0, h0);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> horizontal(-10000.0, 10000.0);
  std::uniform_real_distribution<double> vertical(-200.0, 800.0);
  double worst_round_trip = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(horizontal(rng), horizontal(rng), vertical(rng));
    const Eigen::Vector3d llh = frame.to_geodetic(p);
    const Eigen::Vector3d back = frame.to_enu(llh);
    worst_round_trip = std::max(worst_round_trip, (back - p).norm());
    EXPECT_LT((back - p).norm(), kRoundTripM) << p.transpose();
    EXPECT_LT((reference_enu(lat0, lon0, h0, llh) - back).norm(), kEcefRoundOffM) << p.transpose();
  }
  std::ostringstream text;
  text << worst_round_trip;
  RecordProperty("worst_round_trip_m", text.str());
}

TEST(LocalFrame, RejectsAnInvalidOriginNamingTheField) {
  auto field_of = [](double lat, double lon, double h) -> std::string {
    try {
      const LocalFrame frame(lat, lon, h);
    } catch (const Error& error) {
      return error.where().field;
    }
    return "(no error)";
  };
  EXPECT_EQ(field_of(90.5, 0.0, 0.0), "origin.latitude_deg");
  EXPECT_EQ(field_of(std::nan(""), 0.0, 0.0), "origin.latitude_deg");
  EXPECT_EQ(field_of(0.0, -180.5, 0.0), "origin.longitude_deg");
  EXPECT_EQ(field_of(0.0, 0.0, INFINITY), "origin.height_m");
  EXPECT_EQ(field_of(-90.0, 180.0, -100.0), "(no error)");
}

TEST(LocalFrame, CopiesAreIndependentAndEqual) {
  const LocalFrame a(10.0, 20.0, 5.0);
  LocalFrame b(a);
  LocalFrame c(-45.0, 170.0, 0.0);
  c = a;
  const Eigen::Vector3d llh(10.01, 20.02, 7.0);
  EXPECT_EQ(a.to_enu(llh), b.to_enu(llh));
  EXPECT_EQ(a.to_enu(llh), c.to_enu(llh));
  EXPECT_DOUBLE_EQ(c.latitude_deg(), 10.0);
  EXPECT_DOUBLE_EQ(c.longitude_deg(), 20.0);
  EXPECT_DOUBLE_EQ(c.height_m(), 5.0);
}

}  // namespace
}  // namespace tagnav::geo
