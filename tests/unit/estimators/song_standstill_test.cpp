// Zero-velocity hold of the 5-state filter methods (issue 15 item 3, not in S): GIVEN the
// shared synthetic tunnel drive (song_test_drive.hpp) with a 20 s stop (the speed ramped to 0
// over 4 s, the wheel reading exactly 0 while stopped, the IMU keeping its noise), WHEN
// fusion-ekf, ukf, fukf and dr run with the hold (`standstill:`, on by default since session
// 10), THEN over the stop the estimated position drifts < 0.2 m (its error grows by less; dr's
// position moves less) and the estimated speed stays ~0; without it (`standstill: {enabled:
// false}`, S's model) the same stop lets the position wander, which is what the hold fixes.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <string>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

// Issue 15's target for the drift of the position over a 20 s stop [m].
constexpr double kMaxStopDriftM = 0.2;
// "Speed ~0": the wheel's own 1σ on a moving car is 0.05 m/s; a held car is well below it.
constexpr double kMaxStopSpeedMps = 0.05;
// The detector needs its 1 s window of zero wheel readings; the first epochs of the stop
// still carry the deceleration's last centimetres [s].
constexpr double kSettleS = 1.5;

constexpr double kStopBeginS = 14.0;
constexpr double kStopS = 20.0;

struct StopFigures {
  double drift_m = 0.0;   // largest distance from the position at the start of the hold
  double growth_m = 0.0;  // largest growth of the error against the truth over the hold
  double max_speed_mps = 0.0;
  double error_end_m = 0.0;  // error against the truth at the end of the stop
};

StopFigures stop_figures(const testing::Drive& drive, const std::vector<Estimate>& estimates) {
  StopFigures f;
  const double from = kStopBeginS + kSettleS;
  const double to = kStopBeginS + kStopS;
  const Estimate* first = nullptr;
  for (const Estimate& e : estimates) {
    if (e.t < from || e.t > to) continue;
    if (first == nullptr) first = &e;
    f.drift_m = std::max(f.drift_m, (e.position.head<2>() - first->position.head<2>()).norm());
    const double error = (e.position.head<2>() - drive.at(e.t).p).norm();
    const double error0 = (first->position.head<2>() - drive.at(first->t).p).norm();
    f.growth_m = std::max(f.growth_m, error - error0);
    f.max_speed_mps = std::max(f.max_speed_mps, e.velocity.norm());
    f.error_end_m = (e.position.head<2>() - drive.at(e.t).p).norm();
  }
  return f;
}

testing::Drive stop_drive(unsigned seed) {
  testing::DriveOptions o;
  o.duration_s = 44.0;
  o.accel_mps2 = 0.0;
  o.stop_begin_s = kStopBeginS;
  o.stop_duration_s = kStopS;
  o.seed = seed;
  return testing::make_drive(o);
}

TEST(SongStandstill, EveryFilterMethodHoldsItsPositionOverA20sStop) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const testing::Drive drive = stop_drive(seed);
    for (const char* method : {"fusion-ekf", "ukf", "fukf", "dr"}) {
      // the default configuration: the hold is on since session 10
      auto estimator = make_estimator(method, drive.context(), YAML::Load("{}"));
      const testing::RunOutput output = testing::run(*estimator, drive.events);
      const StopFigures f = stop_figures(drive, output.estimates);
      const std::string label = std::string(method) + " seed " + std::to_string(seed);
      // Away from the truth the estimate moves < 0.2 m; dead reckoning, with nothing to
      // correct it, must not move at all beyond that. The ranged methods' estimate may move
      // further: towards the truth, as the ranges to the standing car accumulate (seeds
      // 101-105: 0.09-0.24 m, ending 0.04-0.12 m from the truth).
      EXPECT_LT(f.growth_m, kMaxStopDriftM) << label;
      if (std::string(method) == "dr") {
        EXPECT_LT(f.drift_m, kMaxStopDriftM) << label;
      }
      EXPECT_LT(f.max_speed_mps, kMaxStopSpeedMps) << label;
      const auto& s = output.summary;
      std::size_t ignored = 0, rejected = 0;
      for (const auto& [reason, n] : s.ignored) ignored += n;
      for (const auto& [reason, n] : s.rejected) rejected += n;
      EXPECT_EQ(s.events_used + ignored + rejected, drive.events.size()) << label;
    }
  }
}

TEST(SongStandstill, WithoutTheHoldTheStopDrifts) {
  // What the hold is for: dead reckoning through the same stop, IMU noise integrated.
  const testing::Drive drive = stop_drive(1);
  auto held = make_estimator("dr", drive.context(), YAML::Load("{}"));  // on by default
  auto free = make_estimator("dr", drive.context(), YAML::Load("{standstill: {enabled: false}}"));
  const StopFigures with = stop_figures(drive, testing::run(*held, drive.events).estimates);
  const StopFigures without = stop_figures(drive, testing::run(*free, drive.events).estimates);
  EXPECT_LT(with.drift_m, kMaxStopDriftM);
  EXPECT_GT(without.max_speed_mps, with.max_speed_mps);
  EXPECT_GT(without.drift_m, with.drift_m);
}

// Session 9 (standstill.keep_position_covariance, on with the hold): the held filter is no
// more certain of its position than when it stopped. The floor is the position covariance
// at the detection, ~0.5 s before the first scored epoch of the stop, so the trace there is
// already a little lower: measured 0.967 (fusion-ekf, ukf), 0.982 (fukf), 1.000 (dr) of the
// trace at 15.5 s over the whole stop, seeds 1-3.
constexpr double kKeptTraceFraction = 0.95;
// Without the floor (session 8's hold) the zero-velocity rows and the standing links' ranges
// shrink it: the ranged methods' trace to 0.50-0.51 of the stop's start, and dr's position
// sigma at the stop collapses from 22 m (1.5 m/s of dead-reckoning growth) to 6.9 m through
// the position-velocity correlation; with the floor it stays 23.9 m.
constexpr double kShrunkTraceFraction = 0.6;

// Smallest trace of the position covariance over the stop, relative to its first epoch, and
// that first trace [m^2].
std::pair<double, double> stop_trace(const testing::Drive& drive, const char* method,
                                     const char* config) {
  auto estimator = make_estimator(method, drive.context(), YAML::Load(config));
  double first = -1.0, smallest = 1e300;
  for (const Estimate& e : testing::run(*estimator, drive.events).estimates) {
    if (e.t < kStopBeginS + kSettleS || e.t > kStopBeginS + kStopS) continue;
    const double trace = e.covariance.trace();
    if (first < 0.0) first = trace;
    smallest = std::min(smallest, trace / first);
  }
  return {smallest, first};
}

TEST(SongStandstill, TheHoldKeepsThePositionCovarianceOfTheStopsStart) {
  for (const unsigned seed : {1u, 2u}) {
    const testing::Drive drive = stop_drive(seed);
    for (const char* method : {"fusion-ekf", "ukf", "fukf", "dr"}) {
      const std::string label = std::string(method) + " seed " + std::to_string(seed);
      const auto kept = stop_trace(drive, method, "{standstill: {enabled: true}}");
      const auto shrunk = stop_trace(
          drive, method, "{standstill: {enabled: true, keep_position_covariance: false}}");
      EXPECT_GT(kept.first, kKeptTraceFraction) << label;
      if (std::string(method) == "dr") {
        // No ranges: the collapse comes with the stop's first zero-velocity rows.
        EXPECT_LT(shrunk.second, kShrunkTraceFraction * kept.second) << label;
      } else {
        EXPECT_LT(shrunk.first, kShrunkTraceFraction) << label;
      }
    }
  }
}

TEST(SongStandstill, AStillImuAtConstantSpeedIsNotAStop) {
  // Without a wheel the detector sees only the IMU, and an IMU at constant velocity on a
  // straight road is as still as a parked one (f = g, no yaw rate). A filter that starts at
  // v = 0 (the benchmark's start: sigma_velocity_mps 2 m/s) must not take that for a stop:
  // the speed bound is its speed plus 2 sigma, not the speed alone (which held the car at 0
  // for the first seconds of the benchmark's togashi_main_0p5_stop_and_go drives). No stop
  // is ever detected, so every estimate equals the run without the hold.
  for (const unsigned seed : {1u, 2u, 3u}) {
    testing::DriveOptions o;
    o.duration_s = 20.0;
    o.accel_mps2 = 0.0;
    o.yaw_rate_amplitude_radps = 0.0;
    o.seed = seed;
    const testing::Drive drive = testing::make_drive(o);
    const auto& start = drive.truth.front();
    const std::string common = "{use_wheel: false, initial: {position: [" +
                               std::to_string(start.p.x()) + ", " + std::to_string(start.p.y()) +
                               "], velocity: [0, 0], yaw: " + std::to_string(start.yaw) + "}";
    for (const char* method : {"fusion-ekf", "ukf", "fukf"}) {
      auto held = make_estimator(method, drive.context(),
                                 YAML::Load(common + ", standstill: {enabled: true}}"));
      auto free = make_estimator(method, drive.context(), YAML::Load(common + "}"));
      const auto with = testing::run(*held, drive.events).estimates;
      const auto without = testing::run(*free, drive.events).estimates;
      const std::string label = std::string(method) + " seed " + std::to_string(seed);
      ASSERT_EQ(with.size(), without.size()) << label;
      ASSERT_FALSE(with.empty()) << label;
      double largest = 0.0;
      for (std::size_t i = 0; i < with.size(); ++i) {
        largest = std::max(largest, (with[i].velocity - without[i].velocity).norm());
      }
      EXPECT_EQ(largest, 0.0) << label;  // the hold never engaged: the same arithmetic
    }
  }
}

TEST(SongStandstill, BadOptionsNameTheirField) {
  const testing::Drive drive = stop_drive(1);
  for (const char* config : {"{standstill: {sigma_mps: 0}}", "{standstill: {window_s: -1}}",
                             "{standstill: {unknown: 1}}"}) {
    EXPECT_THROW((void)make_estimator("fusion-ekf", drive.context(), YAML::Load(config)), Error)
        << config;
  }
}

}  // namespace
}  // namespace tagnav::estimators
