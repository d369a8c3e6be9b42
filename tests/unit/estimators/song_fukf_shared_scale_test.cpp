// fukf's RFID local filter on the shared scale (docs/methods/fukf.md "Long tunnels"; not in
// S). GIVEN the synthetic tunnel drive (song_test_drive.hpp) with sparse readings — tags
// every 30 m, read within 5 m, so the estimate coasts between them and fewer than 4 tags
// are seen per second (S §5.4: beta1 = 0.05, local filter 1 on P / 0.05) — WHEN fukf runs
// with S's update and with `shared_scale_ranges: true`, THEN S's update lets the sigma
// points of P / 0.05 straddle the tags and the ranges are starved, while the shared-scale
// update gives the centralised ukf's error on the same readings.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

testing::Drive sparse_drive(unsigned seed) {
  testing::DriveOptions o;
  o.duration_s = 60.0;
  o.tag_spacing_m = 30.0;
  o.rfid_range_m = 5.0;
  o.seed = seed;
  return testing::make_drive(o);
}

// A start 3 m off along the road with the default initial sigmas (no multilateration fix
// from two tags at a time).
std::string with_start(const testing::Drive& drive, const std::string& options) {
  const auto& start = drive.truth.front();
  const Eigen::Vector2d p = start.p + 3.0 * start.v.normalized();
  return "{initial: {position: [" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
         "], velocity: [" + std::to_string(start.v.x()) + ", " + std::to_string(start.v.y()) +
         "], yaw: " + std::to_string(start.yaw) + ", sigma_position_m: 5}" + options + "}";
}

double rms_of(const char* method, const testing::Drive& drive, const std::string& options) {
  auto estimator = make_estimator(method, drive.context(), YAML::Load(with_start(drive, options)));
  const testing::RunOutput output = testing::run(*estimator, drive.events);
  return testing::rms(testing::position_errors(drive, output.estimates));
}

// Measured on seeds 1-3: S's update 15.4-15.6 m RMS, the shared-scale update 1.97-2.69 m,
// equal to ukf's to the millimetre (the statistically linearised update adds to the fusion
// what the centralised UKF's update adds; only local filter 2's rows stay on P / beta2).
// S's update on these drives: starved, many times the shared-scale error.
constexpr double kStarvedFactor = 3.0;
// The shared-scale fukf against the centralised ukf on the same readings: equal but for the
// wheel and compass rows of local filter 2 (nearly linear) and round-off.
constexpr double kUkfRelative = 0.02;

TEST(SongFukfSharedScale, RangesAreNotStarvedOnTheSharedScale) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const testing::Drive drive = sparse_drive(seed);
    const double paper = rms_of("fukf", drive, "");
    const double shared = rms_of("fukf", drive, ", shared_scale_ranges: true");
    const double ukf = rms_of("ukf", drive, "");
    const std::string label = "seed " + std::to_string(seed);
    EXPECT_GT(paper, kStarvedFactor * shared) << label;  // S's behaviour, kept as the default
    EXPECT_NEAR(shared, ukf, kUkfRelative * ukf) << label;
  }
}

TEST(SongFukfSharedScale, OffByDefault) {
  // S's update stays the default (the regression pins of song_regression_test hold it too).
  const testing::Drive drive = sparse_drive(1);
  auto a = make_estimator("fukf", drive.context(), YAML::Load(with_start(drive, "")));
  auto b = make_estimator("fukf", drive.context(),
                          YAML::Load(with_start(drive, ", shared_scale_ranges: false")));
  const auto ea = testing::run(*a, drive.events).estimates;
  const auto eb = testing::run(*b, drive.events).estimates;
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t i = 0; i < ea.size(); ++i) EXPECT_EQ(ea[i].position, eb[i].position);
}

}  // namespace
}  // namespace tagnav::estimators
