// fukf's RFID local filter on the shared scale (docs/methods/fukf.md "Long tunnels"; not in
// S). GIVEN the synthetic tunnel drive (song_test_drive.hpp) with sparse readings — tags
// every 30 m, read within 5 m, so the estimate coasts between them and fewer than 4 tags
// are seen per second (S §5.4: beta1 = 0.05, local filter 1 on P / 0.05) — WHEN fukf runs
// with S's update and with `shared_scale_ranges: true`, THEN S's update lets the sigma
// points of P / 0.05 straddle the tags and the ranges are starved, while the shared-scale
// update gives the centralised ukf's error on the same readings; since session 11 the
// shared-scale update is the default. With `shared_scale_ranges: false` (S's update, as
// `tagnav reproduce song` runs it) fukf switches to the shared-scale update by itself once
// the ranges it reads disagree with its estimate (`divergence_sigmas`, and since session 9
// sooner by a CUSUM of the signed residuals, `divergence_cusum_*`), and keeps S's update
// while they agree (S's conditions).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "tagnav/core/error.hpp"

#include "tagnav/estimators/fukf.hpp"
#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

testing::Drive sparse_drive(unsigned seed, double rfid_range_m = 5.0) {
  testing::DriveOptions o;
  o.duration_s = 60.0;
  o.tag_spacing_m = 30.0;
  o.rfid_range_m = rfid_range_m;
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

// S's update always (the divergence switch off): the paper's FUKF.
constexpr const char* kPaperUpdate = ", shared_scale_ranges: false, divergence_sigmas: 0";
// S's update with the divergence switch (the default until session 10).
constexpr const char* kSwitchedUpdate = ", shared_scale_ranges: false";

TEST(SongFukfSharedScale, RangesAreNotStarvedOnTheSharedScale) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const testing::Drive drive = sparse_drive(seed);
    const double paper = rms_of("fukf", drive, kPaperUpdate);
    const double shared = rms_of("fukf", drive, ", shared_scale_ranges: true");
    const double ukf = rms_of("ukf", drive, "");
    const std::string label = "seed " + std::to_string(seed);
    EXPECT_GT(paper, kStarvedFactor * shared) << label;  // S's behaviour, opt-in since session 11
    EXPECT_NEAR(shared, ukf, kUkfRelative * ukf) << label;
    EXPECT_EQ(rms_of("fukf", drive, ""), shared) << label;  // the default since session 11
  }
}

// S's update with the switch on the sparse drive read within 8 m (the benchmark tunnels' surveyed
// reach): S's update starves until the median disagreement of the last 20 s (>= 10 range updates)
// exceeds 5 sigma (or the CUSUM engages), then the shared-scale update pulls the estimate
// back. Measured on seeds 1-3: 6.45 / 5.57 / 5.35 m RMS against S's update's 10.05 / 9.24 /
// 9.44 m (ratio 0.57-0.64) and the shared scale's from the start 0.85 / 0.67 / 0.72 m (the error
// grown before the switch stays in the RMS). Read within 5 m the drive gives fewer than 10 range
// updates in 20 s and the switch never engages (the test above).
constexpr double kSwitchedRatio = 0.75;

TEST(SongFukfSharedScale, TheSwitchEngagesWhenTheRangesDisagree) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const testing::Drive drive = sparse_drive(seed, 8.0);
    auto estimator =
        make_estimator("fukf", drive.context(), YAML::Load(with_start(drive, kSwitchedUpdate)));
    const testing::RunOutput output = testing::run(*estimator, drive.events);
    const double automatic = testing::rms(testing::position_errors(drive, output.estimates));
    const double paper = rms_of("fukf", drive, kPaperUpdate);
    const double shared = rms_of("fukf", drive, ", shared_scale_ranges: true");
    const std::string label = "seed " + std::to_string(seed);
    EXPECT_LT(automatic, kSwitchedRatio * paper) << label;
    // The switch comes after the error has grown.
    EXPECT_LT(shared, automatic) << label;
  }
}

// Session 9: the CUSUM on the signed residuals (divergence_cusum_*) engages where the median
// rule cannot. Read within 6 m the sparse drive gives fewer than 10 range updates in 20 s, so
// session 8's median rule never engages (its RMS is S's update's: 13.74 / 12.27 / 13.46 m on
// seeds 1-3); the CUSUM sums the evidence update by update and switches after a few of them
// (8.95 / 8.82 / 9.47 m, ratio 0.65-0.72; the shared scale from the start 2.03 / 1.15 / 1.82).
constexpr double kCusumRatio = 0.8;
// Session 8's switch: the median rule alone, released below 2 sigma.
constexpr const char* kMedianSwitch =
    ", shared_scale_ranges: false, divergence_cusum_limit: 0, recovered_sigmas: 2";

TEST(SongFukfSharedScale, TheCusumEngagesWhereTheMedianCannot) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const testing::Drive drive = sparse_drive(seed, 6.0);
    const double automatic = rms_of("fukf", drive, kSwitchedUpdate);
    const double median = rms_of("fukf", drive, kMedianSwitch);
    const double paper = rms_of("fukf", drive, kPaperUpdate);
    const std::string label = "seed " + std::to_string(seed);
    EXPECT_EQ(median, paper) << label;  // the median rule never engages here
    EXPECT_LT(automatic, kCusumRatio * median) << label;
  }
}

TEST(SongFukfSharedScale, SConditionsKeepSUpdate) {
  // The default drive (tags every 6 m read within 7 m, S §4.1): the ranges agree with the
  // estimate, the switch never engages and every estimate is S's update's to the bit.
  // (S's update with its switch: `shared_scale_ranges: false`, as `reproduce song` runs it.)
  for (const unsigned seed : {1u, 2u}) {
    testing::DriveOptions o;
    o.seed = seed;
    const testing::Drive drive = testing::make_drive(o);
    auto a =
        make_estimator("fukf", drive.context(), YAML::Load(with_start(drive, kSwitchedUpdate)));
    auto b = make_estimator("fukf", drive.context(), YAML::Load(with_start(drive, kPaperUpdate)));
    const auto ea = testing::run(*a, drive.events).estimates;
    const auto eb = testing::run(*b, drive.events).estimates;
    ASSERT_EQ(ea.size(), eb.size());
    ASSERT_FALSE(ea.empty());
    for (std::size_t i = 0; i < ea.size(); ++i) EXPECT_EQ(ea[i].position, eb[i].position);
    EXPECT_FALSE(dynamic_cast<const FukfEstimator&>(*a).shared_scale_active());
  }
}

TEST(SongFukfSharedScale, SwitchOptionsAreChecked) {
  for (const char* bad : {"{divergence_sigmas: -1}", "{divergence_sigmas: 5, recovered_sigmas: 5}",
                          "{divergence_window_s: 0}", "{divergence_min_updates: 0}",
                          "{divergence_cusum_drift: 0}", "{divergence_cusum_limit: -1}"}) {
    EXPECT_THROW(static_cast<void>(FukfOptions::from_yaml(YAML::Load(bad))), Error) << bad;
  }
  // 0 turns the switch off; the hysteresis bound is then not checked.
  EXPECT_NO_THROW(static_cast<void>(FukfOptions::from_yaml(YAML::Load("{divergence_sigmas: 0}"))));
}

}  // namespace
}  // namespace tagnav::estimators
