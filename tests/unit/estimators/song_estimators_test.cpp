// Behaviour of the five Song methods on synthetic drives (song_test_drive.hpp): output
// rates, accuracy in the paper's orders of magnitude, accounting of every event, bad input,
// outages, options. GIVEN/WHEN/THEN in each test's comments.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/fukf.hpp"
#include "tagnav/estimators/registry.hpp"
#include "unit/estimators/song_test_drive.hpp"

namespace tagnav::estimators {
namespace {

using testing::Drive;
using testing::DriveOptions;
using testing::make_drive;
using testing::position_errors;
using testing::rms;
using testing::run;

const char* const kMethods[] = {"multilateration", "rfid-ekf", "fusion-ekf", "fukf", "dr"};

// used + Σ ignored + Σ rejected, summed here rather than with RunSummary::events_accounted()
// so that the helper is checked too.
std::size_t accounted(const RunSummary& summary) {
  std::size_t total = summary.events_used;
  for (const auto& [reason, count] : summary.ignored) total += count;
  for (const auto& [reason, count] : summary.rejected) total += count;
  return total;
}

std::size_t count_of(const std::map<std::string, std::size_t>& counts, const std::string& key) {
  const auto it = counts.find(key);
  return it == counts.end() ? 0 : it->second;
}

template <class Record>
std::size_t events_of_type(const std::vector<io::Event>& events) {
  std::size_t n = 0;
  for (const auto& event : events) n += std::holds_alternative<Record>(event) ? 1 : 0;
  return n;
}

bool all_finite(const std::vector<Estimate>& estimates) {
  for (const auto& e : estimates) {
    if (!e.position.allFinite() || !e.velocity.allFinite() || !std::isfinite(e.yaw) ||
        !e.covariance.allFinite()) {
      return false;
    }
  }
  return true;
}

TEST(SongMethods, AreRegisteredAndAccountForEveryEvent) {
  // GIVEN a 20 s drive; WHEN each method runs with defaults; THEN every event is used or
  // rejected with a reason, nothing is NaN, and the output rate is the method's.
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  for (const char* method : kMethods) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    ASSERT_EQ(estimator->name(), method);
    const auto output = run(*estimator, drive.events);
    EXPECT_EQ(accounted(output.summary), drive.events.size()) << method;
    EXPECT_EQ(output.summary.events_accounted(), drive.events.size()) << method;
    EXPECT_TRUE(all_finite(output.estimates)) << method;
    const bool one_hz =
        std::string(method) == "multilateration" || std::string(method) == "rfid-ekf";
    const double period = one_hz ? 1.0 : 0.1;
    ASSERT_GE(output.estimates.size(), 2u) << method;
    EXPECT_NEAR(output.estimates[1].t - output.estimates[0].t, period, 1e-12) << method;
    EXPECT_EQ(output.summary.epochs, output.estimates.size()) << method;
    // Every grid epoch from 0 to 20 s is either an estimate or a counted epoch without fix.
    EXPECT_EQ(output.summary.epochs + output.summary.epochs_without_fix,
              static_cast<std::size_t>(std::round(20.0 / period)) + 1)
        << method;
  }
}

TEST(SongMethods, ReachThePapersOrdersOfAccuracy) {
  // GIVEN 42-tag-density walls (6 m, S §4.1), ranges with 1 m Gaussian noise and S's sensor
  // noise; THEN the orderings of S Table 3 hold: Fusion-EKF, FUKF << RFID-EKF < DR.
  // RFID-EKF vs multilateration (S Table 2) is NOT asserted: with clean Gaussian ranges the
  // per-epoch fix is good (~1 m), while the 1 Hz random-walk EKF linearises ~v T = 10 m
  // behind the car and lands at ~4 m — S's own RFID-EKF magnitude (4.22 m). S's 48 % gain
  // comes from outliers in real RSSI that this drive does not have (docs/methods/rfid-ekf.md).
  DriveOptions options;
  options.duration_s = 30.0;
  options.range_sigma_m = 1.0;
  options.seed = 5;
  const Drive drive = make_drive(options);
  std::map<std::string, double> error;
  for (const char* method : kMethods) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, drive.events);
    error[method] = rms(position_errors(drive, output.estimates, 5.0));
  }
  EXPECT_LT(error["fusion-ekf"], 1.0);
  EXPECT_LT(error["fukf"], 1.5);
  EXPECT_LT(error["fusion-ekf"], error["rfid-ekf"]);
  EXPECT_LT(error["fukf"], error["rfid-ekf"]);
  EXPECT_LT(error["rfid-ekf"], 6.0);
  EXPECT_LT(error["multilateration"], 3.0);
  // DR starts from the first fix and then drifts; 30 s with S's sensors stays within metres.
  EXPECT_LT(error["dr"], 10.0);
}

TEST(SongMethods, SplitIgnoredFromRejectedOnACleanDrive) {
  // GIVEN a clean 20 s drive (nothing wrong in it); WHEN each method runs with defaults;
  // THEN used + ignored + rejected = events fed, nothing is rejected, and what a method has
  // no model for is ignored: every IMU and wheel event for the RFID-only methods, every range
  // after the initial fix for dr.
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  const std::size_t imu = events_of_type<io::ImuRecord>(drive.events);
  const std::size_t wheel = events_of_type<io::WheelRecord>(drive.events);
  const std::size_t rfid = events_of_type<io::RfidRecord>(drive.events);
  for (const char* method : kMethods) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, drive.events);
    const RunSummary& summary = output.summary;
    EXPECT_EQ(summary.events_used + RunSummary::total(summary.ignored) +
                  RunSummary::total(summary.rejected),
              drive.events.size())
        << method;
    EXPECT_EQ(RunSummary::total(summary.rejected), 0u) << method;
    const std::string name = method;
    if (name == "rfid-ekf" || name == "multilateration") {
      EXPECT_EQ(count_of(summary.ignored, "not used by " + name), imu + wheel) << method;
    }
    if (name == "dr") {
      const std::size_t ignored_ranges = count_of(summary.ignored, "ranges not used by dr");
      EXPECT_GT(ignored_ranges, rfid / 2) << "dr uses ranges only for its first fix";
      EXPECT_LT(ignored_ranges, rfid);
    }
  }
}

TEST(SongMethods, RfidEkfIgnoresWheelSpeedAndRejectsANaNReading) {
  // GIVEN a drive with one extra wheel reading and one NaN RSSI reading; WHEN rfid-ekf runs;
  // THEN every wheel reading (the extra one too) is ignored ("not used by rfid-ekf"), the NaN
  // reading is rejected ("non-finite value"), and the sum still holds.
  DriveOptions options;
  options.duration_s = 10.0;
  const Drive drive = make_drive(options);
  std::vector<io::Event> events;
  for (std::size_t i = 0; i < drive.events.size(); ++i) {
    events.push_back(drive.events[i]);
    if (i == 400) {
      const double t = io::event_time(drive.events[i]);
      events.emplace_back(io::RfidRecord{t, 0, 100, std::numeric_limits<double>::quiet_NaN()});
    }
  }
  auto estimator = make_estimator("rfid-ekf", drive.context(), YAML::Node());
  const auto output = run(*estimator, events);
  const RunSummary& summary = output.summary;
  const std::size_t wheel = events_of_type<io::WheelRecord>(events);
  const std::size_t imu = events_of_type<io::ImuRecord>(events);
  ASSERT_GT(wheel, 0u);
  EXPECT_EQ(count_of(summary.ignored, "not used by rfid-ekf"), wheel + imu);
  EXPECT_EQ(count_of(summary.rejected, "non-finite value"), 1u);
  EXPECT_EQ(count_of(summary.ignored, "non-finite value"), 0u);
  EXPECT_EQ(RunSummary::total(summary.rejected), 1u);
  EXPECT_EQ(summary.events_accounted(), events.size());
}

TEST(SongMethods, CountBadInputAndKeepRunning) {
  // GIVEN a drive with an unknown tag, a NaN reading, a timestamp going backwards and an
  // absurd wheel speed inserted; THEN each is counted under its reason and the run goes on.
  DriveOptions options;
  options.duration_s = 10.0;
  Drive drive = make_drive(options);
  std::vector<io::Event> events;
  for (std::size_t i = 0; i < drive.events.size(); ++i) {
    events.push_back(drive.events[i]);
    if (i == 500) {
      const double t = io::event_time(drive.events[i]);
      events.emplace_back(io::RfidRecord{t, 0, 999999, -75.0});
      events.emplace_back(io::WheelRecord{t, std::numeric_limits<double>::quiet_NaN()});
      events.emplace_back(io::CompassRecord{t - 1.0, 0.0});
      events.emplace_back(io::WheelRecord{t, 300.0});
      events.emplace_back(io::RfidRecord{t, 3, 100, -75.0});  // antenna 3 does not exist
    }
  }
  for (const char* method : kMethods) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, events);
    EXPECT_EQ(output.summary.rejected.at("unknown_tag"), 1u) << method;
    EXPECT_EQ(output.summary.rejected.at("non-finite value"), 1u) << method;
    EXPECT_EQ(output.summary.rejected.at("time going backwards"), 1u) << method;
    EXPECT_EQ(output.summary.rejected.at("absurd wheel speed"), 1u) << method;
    EXPECT_EQ(output.summary.rejected.at("unknown_antenna"), 1u) << method;
    EXPECT_EQ(accounted(output.summary), events.size()) << method;
    EXPECT_TRUE(all_finite(output.estimates)) << method;
  }
}

TEST(SongMethods, RecoverAfterA10sRfidOutageAndA2sImuOutage) {
  // GIVEN no RFID in [8, 18) s and no IMU in [22, 24) s; THEN no NaN, errors during the
  // outages stay bounded (dead reckoning on wheel + compass), and within a few seconds of
  // RFID returning the filters are back to their normal accuracy.
  DriveOptions options;
  options.duration_s = 34.0;
  options.rfid_outage_begin_s = 8.0;
  options.rfid_outage_end_s = 18.0;
  options.imu_outage_begin_s = 22.0;
  options.imu_outage_end_s = 24.0;
  const Drive drive = make_drive(options);
  for (const char* method : {"rfid-ekf", "fusion-ekf", "fukf"}) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, drive.events);
    ASSERT_TRUE(all_finite(output.estimates)) << method;
    const double before = rms(position_errors(drive, output.estimates, 3.0, 8.0));
    const double after = rms(position_errors(drive, output.estimates, 21.0, 34.0));
    EXPECT_LT(after, std::max(1.0, 2.0 * before)) << method << " before " << before;
    if (std::string(method) != "rfid-ekf") {
      // Wheel + compass + IMU keep the fused filters within metres over 10 s without RFID.
      const auto during = position_errors(drive, output.estimates, 8.0, 18.0);
      EXPECT_LT(*std::max_element(during.begin(), during.end()), 5.0) << method;
    }
  }
}

// A 6 s drive accelerating at 0.1 m/s², then nothing for gap_s but one compass row at its
// end (the locate fuzz target's finding, session 17: one IMU sample before a 510 s gap sent
// fusion-ekf 15 km off the map).
Drive drive_then_gap(double gap_s) {
  DriveOptions options;
  options.duration_s = 6.0;
  Drive drive = make_drive(options);
  drive.events.emplace_back(
      io::CompassRecord{drive.truth.back().t + gap_s, drive.truth.back().yaw});
  return drive;
}

TEST(SongMethods, TheLastImuSampleDoesNotDriveAGapInEveryInput) {
  // GIVEN the drive and a 9 s gap (within the 10 s coasting limit) WHEN each fused filter
  // runs THEN its IMU input holds only imu_timeout_s past its sample: the speed at the end is
  // the speed at the gap's start (constant velocity; the held input had added 0.9 m/s).
  const Drive drive = drive_then_gap(9.0);
  const double t_end = drive.truth.back().t;
  for (const char* method : {"fusion-ekf", "ukf", "dr", "fukf"}) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, drive.events);
    ASSERT_TRUE(all_finite(output.estimates)) << method;
    const Estimate* at_gap = nullptr;
    for (const Estimate& e : output.estimates) {
      if (e.t <= t_end + 1e-9) at_gap = &e;
    }
    ASSERT_NE(at_gap, nullptr) << method;
    const Estimate& last = output.estimates.back();
    EXPECT_GT(last.t, t_end + 8.9) << method;
    EXPECT_NEAR(last.velocity.norm(), at_gap->velocity.norm(), 0.3) << method;
  }
}

TEST(SongMethods, AGapInEveryInputBeyondTheCoastingLimitHasNoFix) {
  // GIVEN the drive and a 300 s gap ending in a compass row (no position in it) WHEN each
  // method runs THEN nothing is reported more than 10 s (PipelineOptions::max_coast_s) into
  // the gap, nor after it, and the epochs are counted without fix.
  const Drive drive = drive_then_gap(300.0);
  const double t_end = drive.truth.back().t;
  for (const char* method : {"fusion-ekf", "ukf", "dr", "fukf", "rfid-ekf"}) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, drive.events);
    ASSERT_FALSE(output.estimates.empty()) << method;
    EXPECT_LE(output.estimates.back().t, t_end + 10.0 + 1e-9) << method;
    EXPECT_GT(output.summary.epochs_without_fix, 280u) << method;  // rfid-ekf: 1 Hz
  }
  // max_coast_s beyond the gap: the fused filters report through it (at constant velocity).
  auto estimator = make_estimator("fusion-ekf", drive.context(), YAML::Load("max_coast_s: 1000"));
  const auto output = run(*estimator, drive.events);
  ASSERT_FALSE(output.estimates.empty());
  EXPECT_GT(output.estimates.back().t, t_end + 299.0);
  for (const char* method : {"fusion-ekf", "fukf", "dr", "rfid-ekf", "tight"}) {
    EXPECT_THROW(
        (void)make_estimator(method, drive.context(),
                             YAML::Load("{max_coast_s: 0, ranging: {r1: -70, exponent: 2}}")),
        Error)
        << method;
  }
}

TEST(SongMethods, WorkWithTagsReportingAtTheirOwnPhase) {
  // GIVEN each tag reporting at its own phase (one range per timestamp, as the simulator's
  // ALOHA channel does); THEN the IMU-aided filters still track to metre level (each range
  // applied at its own time), and the RFID-only methods keep tracking but within the ~v T
  // they lose to ranges up to 1 s old at 8-12 m/s (multilateration mixes them in its window).
  DriveOptions options;
  options.duration_s = 20.0;
  options.rfid_phase_spread = true;
  const Drive drive = make_drive(options);
  for (const char* method : kMethods) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, drive.events);
    EXPECT_TRUE(all_finite(output.estimates)) << method;
    const std::string name = method;
    const double bound = name == "dr" ? 10.0 : (name == "fusion-ekf" || name == "fukf") ? 2.0 : 8.0;
    EXPECT_LT(rms(position_errors(drive, output.estimates, 3.0)), bound) << method;
  }
}

TEST(SongMethods, SequentialUpdatesTrackLikeStackedOnes) {
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  for (const char* method : {"rfid-ekf", "fusion-ekf", "fukf"}) {
    auto stacked = make_estimator(method, drive.context(), YAML::Node());
    auto sequential =
        make_estimator(method, drive.context(), YAML::Load("sequential_updates: true"));
    const double e_stacked =
        rms(position_errors(drive, run(*stacked, drive.events).estimates, 3.0));
    const double e_sequential =
        rms(position_errors(drive, run(*sequential, drive.events).estimates, 3.0));
    // Same information, different linearisation points: within 20 % of each other.
    EXPECT_NEAR(e_sequential, e_stacked, 0.2 * e_stacked + 0.05) << method;
  }
}

// RMS of the estimated velocity's component perpendicular to the true heading [m/s] (the
// test drive's truth has no sideways slip: its velocity is along its yaw).
double lateral_velocity_rms(const Drive& drive, const std::vector<Estimate>& estimates) {
  std::vector<double> lateral;
  for (const auto& e : estimates) {
    const double yaw = drive.at(e.t).yaw;
    lateral.push_back(-e.velocity.x() * std::sin(yaw) + e.velocity.y() * std::cos(yaw));
  }
  return rms(lateral);
}

TEST(SongMethods, NonholonomicOptionHoldsTheLateralVelocityAndAccountsForEveryEvent) {
  // GIVEN the test drive, a configured start with the default initial σv = 2 m/s (the start
  // under which the unobserved lateral velocity ran away in the reproduction, song.md);
  // WHEN dr / fusion-ekf / fukf run with the pseudo-measurement (not in S), stacked and
  // sequential; THEN the lateral velocity stays near the truth's 0, well below the run
  // without it, and the pseudo-row is not counted as an input event (the sum still holds).
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  const auto& start = drive.truth.front();
  const std::string initial = "initial: {position: [" + std::to_string(start.p.x()) + ", " +
                              std::to_string(start.p.y()) + "], velocity: [" +
                              std::to_string(start.v.x()) + ", " + std::to_string(start.v.y()) +
                              "], yaw: " + std::to_string(start.yaw) + "}";
  for (const char* method : {"dr", "fusion-ekf", "fukf"}) {
    for (const char* sequential : {"false", "true"}) {
      // fukf with S's range update: the shared-scale default (session 11) keeps the lateral
      // velocity near 0 by itself (0.026 m/s without the row), leaving nothing to compare.
      const std::string common =
          "{" + initial + ", sequential_updates: " + sequential +
          (std::string(method) == "fukf" ? ", shared_scale_ranges: false" : "");
      auto off = make_estimator(method, drive.context(), YAML::Load(common + "}"));
      auto on = make_estimator(method, drive.context(),
                               YAML::Load(common + ", nonholonomic_sigma_mps: 0.2}"));
      const auto out_off = run(*off, drive.events);
      const auto out_on = run(*on, drive.events);
      const std::string label = std::string(method) + " sequential " + sequential;
      EXPECT_EQ(out_on.summary.events_accounted(), drive.events.size()) << label;
      EXPECT_EQ(out_on.summary.events_used, out_off.summary.events_used) << label;
      EXPECT_TRUE(all_finite(out_on.estimates)) << label;
      const double lateral_off = lateral_velocity_rms(drive, out_off.estimates);
      const double lateral_on = lateral_velocity_rms(drive, out_on.estimates);
      // Measured 0.030 m/s with it, 0.06-0.40 without (dr the most: nothing else holds
      // its velocity). The bound leaves ~65 % margin over the 100 Hz, σ 0.2 m/s rows.
      constexpr double kLateralOnMps = 0.05;
      EXPECT_LT(lateral_on, kLateralOnMps) << label;
      EXPECT_LT(lateral_on, 0.5 * lateral_off) << label;
      if (std::string(method) == "dr") {
        // Without sideways drift DR follows the truth (no compass bias on this drive).
        EXPECT_LT(rms(position_errors(drive, out_on.estimates)),
                  0.5 * rms(position_errors(drive, out_off.estimates)))
            << label;
      }
    }
  }
}

TEST(SongMethods, RejectUnknownAndInvalidOptionsNamingTheKey) {
  DriveOptions options;
  options.duration_s = 1.0;
  const Drive drive = make_drive(options);
  for (const char* method : kMethods) {
    try {
      (void)make_estimator(method, drive.context(), YAML::Load("output_rate: 5"));
      FAIL() << method << " accepted an unknown key";
    } catch (const Error& e) {
      EXPECT_EQ(e.where().field, "output_rate") << method;
      EXPECT_EQ(e.where().line, 1u) << method;
    }
    try {
      (void)make_estimator(method, drive.context(), YAML::Load("ranging: {exponent: -1}"));
      FAIL() << method << " accepted a negative exponent";
    } catch (const Error& e) {
      EXPECT_EQ(e.where().field, "ranging.exponent") << method;
    }
    try {
      (void)make_estimator(method, drive.context(), YAML::Load("initial: {positon: [1, 2]}"));
      FAIL() << method << " accepted a misspelt nested key";
    } catch (const Error& e) {
      EXPECT_EQ(e.where().field, "initial.positon") << method;
    }
    // A complex key is no option name: a tagnav::Error with its line, not yaml-cpp's
    // exception (fuzz/method_config_fuzz.cpp found it, session 9).
    try {
      (void)make_estimator(method, drive.context(),
                           YAML::Load("output_rate_hz: 1\n? [a, b]\n: 1\n"));
      FAIL() << method << " accepted a list as an option name";
    } catch (const Error& e) {
      EXPECT_EQ(e.where().line, 2u) << method;
      EXPECT_NE(std::string(e.what()).find("plain text key"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(
      (void)make_estimator("fukf", drive.context(), YAML::Load("beta_few_tags: [0.5, 0.6]")),
      Error);
  EXPECT_THROW((void)make_estimator("fukf", drive.context(), YAML::Load("ukf: {alpha: 0}")), Error);
  EXPECT_THROW((void)make_estimator("dr", drive.context(), YAML::Load("use_ranges: true")), Error);
}

// On a 0-255 dataset the dBm default r1 would turn every reading into a range out of limits
// and the filter would silently never initialise: every method that needs ranges refuses to
// start without a way to convert RSSI, and says how to give one.
TEST(SongMethods, RefuseNormalisedRssiWithoutARangingModel) {
  DriveOptions options;
  options.duration_s = 1.0;
  Drive drive = make_drive(options);
  drive.meta.rssi_unit = io::RssiUnit::kNormalised255;
  for (const char* method : kMethods) {
    const std::string name = method;
    const bool needs_ranges = name != "dr";
    if (needs_ranges) {
      try {
        (void)make_estimator(method, drive.context(), YAML::Node());
        FAIL() << method << " accepted 0-255 RSSI with the dBm default";
      } catch (const Error& e) {
        EXPECT_EQ(e.where().field, "rssi_unit") << method;
        EXPECT_NE(std::string(e.what()).find("--ranging"), std::string::npos) << method;
      }
    }
    // An explicit r1 (here in the 0-255 unit) is a way to convert.
    EXPECT_NO_THROW((void)make_estimator(method, drive.context(), YAML::Load("ranging: {r1: 170}")))
        << method;
  }
  // dr needs ranges only for its first fix: with the initial position given it runs without.
  EXPECT_NO_THROW(
      (void)make_estimator("dr", drive.context(), YAML::Load("initial: {position: [0, 0]}")));
  EXPECT_THROW((void)make_estimator("dr", drive.context(), YAML::Node()), Error);
}

TEST(Fukf, ChoosesTheInformationSharingCoefficientsByTagCount) {
  // GIVEN 6 m wall spacing (>= 4 tags in view) THEN beta = 0.8 / 0.2; GIVEN tags every 30 m
  // (S's reduced layout, mostly < 4 tags) THEN mostly 0.05 / 0.95 (S §5.4).
  DriveOptions dense;
  dense.duration_s = 10.0;
  dense.rfid_range_m = 9.0;
  const Drive dense_drive = make_drive(dense);
  FukfEstimator dense_fukf(dense_drive.context(), FukfOptions{});
  (void)run(dense_fukf, dense_drive.events);
  EXPECT_EQ(dense_fukf.last_betas(), Eigen::Vector2d(0.8, 0.2));

  DriveOptions sparse = dense;
  sparse.tag_spacing_m = 30.0;
  sparse.rfid_range_m = 6.0;
  const Drive sparse_drive = make_drive(sparse);
  FukfOptions configured;
  configured.common.initial.position = Eigen::Vector2d::Zero();
  FukfEstimator sparse_fukf(sparse_drive.context(), configured);
  (void)run(sparse_fukf, sparse_drive.events);
  EXPECT_EQ(sparse_fukf.last_betas(), Eigen::Vector2d(0.05, 0.95));
  // Both local covariances stay symmetric positive-definite.
  for (int j = 0; j < 2; ++j) {
    const auto& P = sparse_fukf.local_filter(j)->covariance();
    EXPECT_TRUE(P.isApprox(P.transpose()));
    EXPECT_EQ(Eigen::LLT<song::StateMatrix>(P).info(), Eigen::Success);
  }
}

}  // namespace
}  // namespace tagnav::estimators
