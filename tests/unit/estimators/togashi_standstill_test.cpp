// Standstill of the `togashi` estimator (issue 15 item 3): the zero-velocity detector on its
// own, and a stop-and-go drive on which the estimator must hold the car while it stands.
#include "tagnav/estimators/togashi_standstill.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/togashi.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators {
namespace {

constexpr double kGravity = 9.80665;
constexpr double kR1Dbm = -70.0;       // T Tab. V
constexpr double kImuRateHz = 30.0;    // T Tab. IV
constexpr double kAccelSigma = 0.05;   // the togashi simulator profile's accelerometer noise
constexpr double kGyroSigma = 0.0035;  // 0.2 deg/s
constexpr double kCruiseMps = 8.0;
// Pin of the settled standstill drift on the drives below: measured 0.21-0.49 m (values at
// the assertions; the wheel drive 0.30 m), with a margin for other compilers' rounding of the
// same arithmetic. Issue 14's target, 0.1 m, is not met (docs/methods/togashi.md, "Standstill").
constexpr double kSettledDriftPinM = 0.6;

io::ImuRecord imu_sample(double t, double forward_accel, std::mt19937& rng) {
  std::normal_distribution<double> accel_noise(0.0, kAccelSigma);
  std::normal_distribution<double> gyro_noise(0.0, kGyroSigma);
  io::ImuRecord sample;
  sample.t = t;
  sample.accel = {forward_accel + accel_noise(rng), accel_noise(rng), kGravity + accel_noise(rng)};
  sample.gyro = {gyro_noise(rng), gyro_noise(rng), gyro_noise(rng)};
  return sample;
}

// --- the detector -----------------------------------------------------------------------------

TEST(TogashiStandstillDetector, StillImuStopsOnlyASlowCar) {
  togashi::StandstillOptions options;
  std::mt19937 rng(7);
  togashi::StandstillDetector slow(options, kAccelSigma, kGravity);
  togashi::StandstillDetector cruising(options, kAccelSigma, kGravity);
  for (int k = 0; k <= 60; ++k) {
    const io::ImuRecord sample = imu_sample(k / kImuRateHz, 0.0, rng);
    slow.add(sample);
    cruising.add(sample);
  }
  // GIVEN two seconds of a still IMU: the speed is constant, 0 or a steady cruise
  EXPECT_EQ(slow.evidence(2.0), togashi::StandstillDetector::Evidence::kStill);
  // THEN only a small velocity in use makes it a stop; no velocity known makes none
  EXPECT_TRUE(slow.update(2.0, true, 0.6));
  // AND the stop is dated back to where the IMU became still (the first sample, t = 0)
  EXPECT_DOUBLE_EQ(slow.since(), 0.0);
  EXPECT_FALSE(cruising.update(2.0, true, kCruiseMps));
  EXPECT_FALSE(cruising.update(2.0, false, 0.0));
}

TEST(TogashiStandstillDetector, AStartFromRestEndsTheStop) {
  togashi::StandstillOptions options;
  std::mt19937 rng(8);
  togashi::StandstillDetector detector(options, kAccelSigma, kGravity);
  int k = 0;
  for (; k <= 90; ++k) detector.add(imu_sample(k / kImuRateHz, 0.0, rng));
  ASSERT_TRUE(detector.update(3.0, true, 0.3));
  // WHEN the car pulls away gently (0.5 m/s^2: |f| changes by only 0.013 m/s^2, a quarter of
  // one sample's noise, but the direction of f leaves the stop's by 0.05 rad)
  for (; k <= 120; ++k) detector.add(imu_sample(k / kImuRateHz, 0.5, rng));
  // THEN the stop ends at the next epoch, whatever the velocity in use says
  EXPECT_FALSE(detector.update(4.0, true, 0.0));
}

TEST(TogashiStandstillDetector, DecelerationAndCurvesAreMotion) {
  togashi::StandstillOptions options;
  std::mt19937 rng(9);
  togashi::StandstillDetector braking(options, kAccelSigma, kGravity);
  togashi::StandstillDetector turning(options, kAccelSigma, kGravity);
  for (int k = 0; k <= 30; ++k) {
    braking.add(imu_sample(k / kImuRateHz, -2.3, rng));  // 25 km/h to 0 in 3 s
    io::ImuRecord sample = imu_sample(k / kImuRateHz, 0.0, rng);
    sample.gyro.z() += 0.05;  // a 40 m curve at 2 m/s
    turning.add(sample);
  }
  EXPECT_EQ(braking.evidence(1.0), togashi::StandstillDetector::Evidence::kMoving);
  EXPECT_EQ(turning.evidence(1.0), togashi::StandstillDetector::Evidence::kMoving);
  EXPECT_FALSE(braking.update(1.0, true, 0.1));
}

TEST(TogashiStandstillDetector, WheelAtZeroIsAStopWithoutASpeedEstimate) {
  togashi::StandstillOptions options;
  togashi::StandstillDetector detector(options, kAccelSigma, kGravity);
  for (int k = 0; k <= 100; ++k) detector.add(io::WheelRecord{k * 0.02, 0.0});
  EXPECT_TRUE(detector.update(2.0, false, 0.0));
  for (int k = 101; k <= 150; ++k) detector.add(io::WheelRecord{k * 0.02, 0.4});
  EXPECT_FALSE(detector.update(3.0, false, 0.0));
}

TEST(TogashiStandstillDetector, BadOptionsAreRefusedWithTheirKey) {
  togashi::StandstillOptions options;
  options.window_s = 0.0;
  try {
    togashi::StandstillDetector detector(options, kAccelSigma, kGravity);
    FAIL() << "window 0 accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "standstill.window_s");
  }
  const YAML::Node node = YAML::Load("standstill:\n  max_speed_mps: -1\n");
  try {
    (void)TogashiOptions::from_yaml(node, "togashi.yaml");
    FAIL() << "negative speed accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "standstill.max_speed_mps");
    EXPECT_EQ(error.where().line, 2u);
  }
  EXPECT_FALSE(
      TogashiOptions::from_yaml(YAML::Load("standstill: {enabled: false}")).standstill.enabled);
}

// --- the estimator on a stop-and-go drive -----------------------------------------------------

/// A straight drive along +x past tags every 1 m on both edges of a 3.5 m road: 8 m/s for 4 s,
/// braking at 4 m/s^2 to a stop at x = 40 m (6 s), standing 20 s, pulling away at 4 m/s^2 to
/// 8 m/s (26-28 s), on until 32 s. RSSI from exact ranges with 1 dB noise, a noisy 30 Hz IMU.
struct StopAndGoDrive {
  static constexpr double kStopStart = 6.0;
  static constexpr double kStopEnd = 26.0;
  static constexpr double kDuration = 32.0;
  bool wheel = false;
  unsigned seed = 1;
  io::DatasetMeta meta;
  site::TagDatabase tags;
  std::vector<io::Event> events;

  static double x(double t) {
    if (t <= 4.0) return kCruiseMps * t;
    if (t <= kStopStart) {
      const double tau = t - 4.0;
      return 32.0 + kCruiseMps * tau - 2.0 * tau * tau;
    }
    if (t <= kStopEnd) return 40.0;
    if (t <= kStopEnd + 2.0) {
      const double tau = t - kStopEnd;
      return 40.0 + 2.0 * tau * tau;
    }
    return 48.0 + kCruiseMps * (t - kStopEnd - 2.0);
  }
  static double speed(double t) {
    if (t <= 4.0) return kCruiseMps;
    if (t <= kStopStart) return kCruiseMps - 4.0 * (t - 4.0);
    if (t <= kStopEnd) return 0.0;
    if (t <= kStopEnd + 2.0) return 4.0 * (t - kStopEnd);
    return kCruiseMps;
  }
  static double accel(double t) {
    if (t > 4.0 && t <= kStopStart) return -4.0;
    if (t > kStopEnd && t <= kStopEnd + 2.0) return 4.0;
    return 0.0;
  }
  static Eigen::Vector3d centre(double t) { return {x(t), 0.0, 0.0}; }

  void build() {
    meta.antennas = {{1.75, 0.75, 1.0}, {1.75, -0.75, 1.0}, {-1.75, 0.75, 1.0}, {-1.75, -0.75, 1.0},
                     {0.0, 0.75, 1.0},  {0.0, -0.75, 1.0},  {1.75, 0.0, 1.0},   {-1.75, 0.0, 1.0}};
    meta.imu = {true, kImuRateHz, kAccelSigma};
    std::vector<site::Tag> tag_list;
    io::TagId id = 1;
    for (double tx = -30.0; tx <= 120.0; tx += 1.0) {
      for (const double ty : {-1.75, 1.75}) {
        site::Tag tag;
        tag.id = id++;
        tag.position_enu = Eigen::Vector3d(tx, ty, 0.0);
        tag_list.push_back(tag);
      }
    }
    tags = site::TagDatabase(tag_list);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> phase(0.0, 3.0);  // T Tab. IV: 3 s interval
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> rssi_noise(0.0, 1.0);
    std::vector<std::pair<double, io::Event>> timed;
    for (const site::Tag& tag : tags.tags()) {
      for (double t = phase(rng); t < kDuration; t += 3.0) {
        for (std::size_t a = 0; a < meta.antennas.size(); ++a) {
          const double d = (centre(t) + meta.antennas[a] - tag.position_enu).norm();
          if (d > 15.0 || unit(rng) > 0.35) continue;
          const double rssi = kR1Dbm - 20.0 * std::log10(d) + rssi_noise(rng);
          timed.emplace_back(t, io::RfidRecord{t, static_cast<int>(a), tag.id, rssi});
        }
      }
    }
    for (int k = 0; k <= static_cast<int>(kDuration * kImuRateHz); ++k) {
      const double t = k / kImuRateHz;
      timed.emplace_back(t, imu_sample(t, accel(t), rng));
      if (wheel && k % 3 == 0) timed.emplace_back(t, io::WheelRecord{t, speed(t)});
    }
    std::stable_sort(timed.begin(), timed.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [t, event] : timed) events.push_back(event);
  }

  [[nodiscard]] EstimatorContext context() const {
    EstimatorContext context;
    context.meta = &meta;
    context.tags = &tags;
    return context;
  }
};

struct StopFigures {
  double first_held_t = NAN;  ///< first epoch the estimator held the car
  double drift_m = 0.0;       ///< largest distance from that epoch's estimate until the stop ends
  double settled_drift_m = 0.0;  ///< the same from the estimate 3 s later (see kSettleS)
  double mean_error_m = 0.0;     ///< over the epochs of the stop from first_held_t
  double max_speed_mps = 0.0;    ///< reported, during the held epochs
  int held_while_moving = 0;     ///< stopped epochs whose car was moving in their window
};

// A stop's first fixes use the receptions since it began (1-2 s: a third to two thirds of the
// tags, each transmits every 3 s, T Tab. IV); from 3 s on every tag in range is in the window.
constexpr double kSettleS = 3.0;

StopFigures run_stop_and_go(const StopAndGoDrive& drive, const TogashiOptions& options,
                            std::vector<Estimate>* estimates_out = nullptr, double from_t = NAN) {
  TogashiEstimator estimator(drive.context(), options);
  std::vector<Estimate> estimates;
  for (const auto& event : drive.events) estimator.process(event, estimates);
  estimator.finish(estimates);
  StopFigures figures;
  std::size_t k = 0;
  Eigen::Vector3d held = Eigen::Vector3d::Zero();
  Eigen::Vector3d settled = Eigen::Vector3d::Zero();
  double settled_t = NAN;
  double error_sum = 0.0;
  int error_count = 0;
  for (const TogashiEpoch& epoch : estimator.epochs()) {
    if (!epoch.fix) continue;
    const Estimate& estimate = estimates.at(k++);
    EXPECT_DOUBLE_EQ(estimate.t, epoch.t);
    if (epoch.stopped && std::isnan(from_t)) {
      const bool moving_in_window =
          StopAndGoDrive::speed(epoch.t) > 0.0 || StopAndGoDrive::speed(epoch.t - 1.0) > 0.0;
      if (moving_in_window) ++figures.held_while_moving;
      if (std::isnan(figures.first_held_t)) {
        figures.first_held_t = epoch.t;
        held = estimate.position;
      }
      figures.max_speed_mps = std::max(figures.max_speed_mps, estimate.velocity.norm());
    }
    // The stop from the epoch the detector found it, or from `from_t` (the run without the
    // detector is measured over the epochs of the run with it).
    if (!std::isnan(from_t) && std::isnan(figures.first_held_t) && epoch.t >= from_t) {
      figures.first_held_t = epoch.t;
      held = estimate.position;
    }
    if (std::isnan(figures.first_held_t) || epoch.t > StopAndGoDrive::kStopEnd) continue;
    figures.drift_m = std::max(figures.drift_m, (estimate.position - held).head<2>().norm());
    if (epoch.t >= figures.first_held_t + kSettleS) {
      if (std::isnan(settled_t)) {
        settled_t = epoch.t;
        settled = estimate.position;
      }
      figures.settled_drift_m =
          std::max(figures.settled_drift_m, (estimate.position - settled).head<2>().norm());
    }
    error_sum += (estimate.position - drive.centre(epoch.t)).head<2>().norm();
    ++error_count;
  }
  figures.mean_error_m = error_count > 0 ? error_sum / error_count : NAN;
  if (estimates_out != nullptr) *estimates_out = estimates;
  return figures;
}

TEST(TogashiStandstill, ImuOnlyStopIsHeld) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    StopAndGoDrive drive;
    drive.seed = seed;
    drive.build();
    std::vector<Estimate> estimates;
    const StopFigures held = run_stop_and_go(drive, TogashiOptions{}, &estimates);
    TogashiOptions off;
    off.standstill.enabled = false;
    const StopFigures walked = run_stop_and_go(drive, off, nullptr, held.first_held_t);
    // THEN the stop is found within two epochs of its start and never while moving
    EXPECT_LE(held.first_held_t, StopAndGoDrive::kStopStart + 2.0) << "seed " << seed;
    EXPECT_EQ(held.held_while_moving, 0) << "seed " << seed;
    // AND the reported speed is exactly 0 while held
    EXPECT_EQ(held.max_speed_mps, 0.0) << "seed " << seed;
    // AND once settled the estimate stands: it moves 0.21 / 0.41 / 0.49 m over the remaining
    // 16-17 s (seeds 1-3), against 0.75 / 2.48 / 2.84 m over the same epochs without the
    // detector, and errs 0.24 / 0.20 / 0.46 m on average against 0.71 / 0.75 / 1.08 m.
    // Issue 14's 0.1 m is not met: the running mean of fixes that scatter by 0.3-0.5 m
    // still moves by that much (docs/methods/togashi.md, "Standstill").
    EXPECT_LT(held.settled_drift_m, kSettledDriftPinM) << "seed " << seed;
    EXPECT_LT(held.settled_drift_m, 0.5 * walked.settled_drift_m) << "seed " << seed;
    EXPECT_LT(held.mean_error_m, walked.mean_error_m) << "seed " << seed;
    // AND the car moves on afterwards: an estimate every second to the end, finite
    const auto after = std::count_if(estimates.begin(), estimates.end(), [](const Estimate& e) {
      return e.t > StopAndGoDrive::kStopEnd + 1.0;
    });
    EXPECT_GE(after, 4) << "seed " << seed;
    for (const Estimate& e : estimates) ASSERT_TRUE(e.position.allFinite());
  }
}

TEST(TogashiStandstill, WheelStopIsHeldAndWheelEventsAreUsed) {
  StopAndGoDrive drive;
  drive.wheel = true;
  drive.build();
  TogashiEstimator estimator(drive.context(), TogashiOptions{});
  std::vector<Estimate> estimates;
  for (const auto& event : drive.events) estimator.process(event, estimates);
  estimator.finish(estimates);
  EXPECT_EQ(estimator.summary().ignored.count("not used by togashi"), 0u);
  EXPECT_EQ(estimator.summary().events_accounted(), drive.events.size());
  const StopFigures held = run_stop_and_go(drive, TogashiOptions{});
  // A wheel at 0 needs no velocity estimate: the stop is found one window after it begins.
  EXPECT_LE(held.first_held_t, StopAndGoDrive::kStopStart + 1.0 + 1e-9);
  EXPECT_EQ(held.held_while_moving, 0);
  EXPECT_EQ(held.max_speed_mps, 0.0);
  EXPECT_LT(held.settled_drift_m, kSettledDriftPinM);
}

}  // namespace
}  // namespace tagnav::estimators
