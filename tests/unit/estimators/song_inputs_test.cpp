// The inputs of issue 12 on the Song methods and the event pipeline: ranging-radio ranges
// (ranges.csv), GNSS fixes (gnss.csv), odometry without an accelerometer, starts from a time
// or a GNSS fix, a method that cannot start, sensor switches and the reorder window. Each on
// the synthetic drive of song_test_drive.hpp, transformed in the test.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "song_test_drive.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"

namespace tagnav::estimators {
namespace {

using testing::Drive;
using testing::DriveOptions;
using testing::make_drive;
using testing::position_errors;
using testing::rms;
using testing::run;

std::size_t count_of(const std::map<std::string, std::size_t>& counts, const std::string& key) {
  const auto it = counts.find(key);
  return it == counts.end() ? 0 : it->second;
}

template <class Record>
std::size_t events_of_type(const std::vector<io::Event>& events) {
  return static_cast<std::size_t>(std::count_if(events.begin(), events.end(), [](const auto& e) {
    return std::holds_alternative<Record>(e);
  }));
}

// The drive's RSSI readings as ranging-radio distances: the distance the estimators' default
// log-distance law (r1 = -70 dBm, n = 2) gives for each RSSI, σ not stated in the row.
std::vector<io::Event> as_radio_ranges(const std::vector<io::Event>& events, double r1) {
  std::vector<io::Event> out;
  for (const auto& event : events) {
    if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
      const double d = std::pow(10.0, (r1 - rfid->rssi) / 20.0);
      out.emplace_back(io::RangeRecord{rfid->t, rfid->antenna, rfid->tag_id, d, 0.0});
    } else {
      out.push_back(event);
    }
  }
  return out;
}

// GNSS fixes at 1 Hz with σ per axis, none in [outage_begin, outage_end); RFID removed.
std::vector<io::Event> with_gnss(const Drive& drive, double sigma_m, double outage_begin,
                                 double outage_end, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<io::Event> out;
  double next_fix = 0.0;
  for (const auto& event : drive.events) {
    const double t = io::event_time(event);
    if (t >= next_fix - 1e-9) {
      next_fix += 1.0;
      if (!(t >= outage_begin && t < outage_end)) {
        io::GnssRecord fix;
        fix.t = t;
        const Eigen::Vector2d p = drive.at(t).p;
        fix.position =
            Eigen::Vector3d(p.x() + sigma_m * gauss(rng), p.y() + sigma_m * gauss(rng), 0.0);
        fix.sigma_h_m = sigma_m;
        out.emplace_back(fix);
      }
    }
    if (std::holds_alternative<io::RfidRecord>(event)) continue;
    out.push_back(event);
  }
  std::stable_sort(out.begin(), out.end(), [](const io::Event& a, const io::Event& b) {
    return io::event_time(a) < io::event_time(b);
  });
  return out;
}

// Final-state agreement of two runs on the same distances: the RSSI -> range conversion and
// the radio range differ by one pow/log10 round trip (~1e-15 relative), which a 20 s filter
// run amplifies to well below a micrometre.
constexpr double kSameDistancesM = 1e-6;

TEST(SongInputs, RadioRangesGiveTheResultsOfTheSameDistancesFromRssi) {
  // GIVEN the drive's RSSI readings and the same distances as ranges.csv rows (σ not
  // stated, ranging.radio_sigma_m = range_sigma_m); WHEN each range method runs on both;
  // THEN the estimates agree and no range is rejected or ignored.
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  const std::vector<io::Event> radio = as_radio_ranges(drive.events, options.r1);
  for (const char* method : {"multilateration", "rfid-ekf", "fusion-ekf", "ukf", "fukf"}) {
    const YAML::Node config = YAML::Load("{ranging: {radio_sigma_m: 1.0}}");
    auto rssi_run = make_estimator(method, drive.context(), config);
    auto radio_run = make_estimator(method, drive.context(), config);
    const auto a = run(*rssi_run, drive.events);
    const auto b = run(*radio_run, radio);
    ASSERT_EQ(a.estimates.size(), b.estimates.size()) << method;
    ASSERT_FALSE(b.estimates.empty()) << method;
    for (std::size_t i = 0; i < a.estimates.size(); ++i) {
      EXPECT_NEAR((a.estimates[i].position - b.estimates[i].position).norm(), 0.0, kSameDistancesM)
          << method << " epoch " << i;
    }
    EXPECT_EQ(a.summary.events_used, b.summary.events_used) << method;
    EXPECT_EQ(RunSummary::total(b.summary.rejected), 0u) << method;
    EXPECT_EQ(b.summary.events_accounted(), radio.size()) << method;
  }
}

TEST(SongInputs, SubMetreRadioRangesAreUsedAndDrIgnoresRanges) {
  // GIVEN radio ranges including some below RSSI's 0.05 m floor and one beyond the radio
  // limit; WHEN fusion-ekf and dr run; THEN fusion-ekf rejects only the one beyond the limit
  // as "range out of limits", and dr counts every range after its start as ignored, none
  // rejected (docs/methods/dr.md).
  DriveOptions options;
  options.duration_s = 10.0;
  const Drive drive = make_drive(options);
  std::vector<io::Event> events = as_radio_ranges(drive.events, options.r1);
  std::size_t ranges = 0;
  for (auto& event : events) {
    if (auto* range = std::get_if<io::RangeRecord>(&event)) {
      if (++ranges % 10 == 0) range->range_m = 0.02;  // a UWB anchor right beside the antenna
      if (ranges == 7) range->range_m = 500.0;        // beyond radio_max_range_m (200 m)
    }
  }
  auto fusion = make_estimator("fusion-ekf", drive.context(), YAML::Node());
  const auto f = run(*fusion, events);
  EXPECT_EQ(count_of(f.summary.rejected, "range out of limits"), 1u);
  auto dr = make_estimator("dr", drive.context(), YAML::Node());
  const auto d = run(*dr, events);
  EXPECT_EQ(count_of(d.summary.rejected, "range out of limits"), 0u);
  EXPECT_GT(count_of(d.summary.ignored, "ranges not used by dr"), ranges / 2);
  EXPECT_EQ(d.summary.events_accounted(), events.size());
}

TEST(SongInputs, GnssFixesStartTheFiltersAndBridgeAnOutage) {
  // GIVEN no tags heard, GNSS fixes (σ 1 m, 1 Hz) with a 10 s outage in [8, 18) s and no
  // initial state; WHEN the GNSS-capable methods run; THEN each starts from the first fix
  // (first estimate within a second), stays within metres outside the outage, and every
  // fix after the start is used.
  DriveOptions options;
  options.duration_s = 30.0;
  const Drive drive = make_drive(options);
  const std::vector<io::Event> events = with_gnss(drive, 1.0, 8.0, 18.0, 7);
  const std::size_t fixes = events_of_type<io::GnssRecord>(events);
  struct Bound {
    const char* method;
    double rms_m;  // measured 0.74-0.89 m (fusion filters), 1.7-3.2 m (rfid-ekf): ~3x room
  };
  for (const Bound& bound :
       {Bound{"fusion-ekf", 2.5}, Bound{"ukf", 2.5}, Bound{"fukf", 3.0}, Bound{"rfid-ekf", 8.0}}) {
    auto estimator = make_estimator(bound.method, drive.context(), YAML::Node());
    const auto output = run(*estimator, events);
    ASSERT_FALSE(output.estimates.empty()) << bound.method;
    EXPECT_LT(output.estimates.front().t, 1.0) << bound.method;
    EXPECT_TRUE(output.summary.not_started_reason.empty()) << bound.method;
    const double before = rms(position_errors(drive, output.estimates, 2.0, 8.0));
    const double after = rms(position_errors(drive, output.estimates, 20.0, 30.0));
    EXPECT_LT(before, bound.rms_m) << bound.method;
    EXPECT_LT(after, bound.rms_m) << bound.method;
    ::testing::Test::RecordProperty(std::string(bound.method) + "_rms_m",
                                    std::to_string(before) + " / " + std::to_string(after));
    EXPECT_EQ(count_of(output.summary.rejected, "gnss fix gated"), 0u) << bound.method;
    EXPECT_EQ(output.summary.events_accounted(), events.size()) << bound.method;
    EXPECT_GE(output.summary.events_used, fixes) << bound.method;
  }
}

TEST(SongInputs, AGnssOutlierIsGatedAndCounted) {
  // GIVEN the GNSS drive with one fix 60 m off (multipath at a portal); WHEN fusion-ekf and
  // fukf run with the default GNSS gate (0.999); THEN that fix is rejected as
  // "gnss fix gated" and the track is not pulled away.
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  std::vector<io::Event> events = with_gnss(drive, 1.0, -1.0, -1.0, 3);
  int fix_index = 0;
  for (auto& event : events) {
    if (auto* fix = std::get_if<io::GnssRecord>(&event); fix && ++fix_index == 12) {
      fix->position.x() += 60.0;
    }
  }
  for (const char* method : {"fusion-ekf", "fukf", "ukf", "rfid-ekf"}) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, events);
    EXPECT_EQ(count_of(output.summary.rejected, "gnss fix gated"), 1u) << method;
    const auto errors = position_errors(drive, output.estimates, 11.0, 14.0);
    ASSERT_FALSE(errors.empty()) << method;
    EXPECT_LT(*std::max_element(errors.begin(), errors.end()), 10.0) << method;
  }
}

TEST(SongInputs, OdometryWithoutAccelerometerDrivesDrAndFusion) {
  // GIVEN the drive with IMU and wheel replaced by odometry (speed σ 0.05 m/s, yaw rate
  // σ 0.2 °/s at 100 Hz) and a known start; WHEN dr and fusion-ekf run; THEN dr stays
  // within metres over 20 s (constant speed between odometry samples, heading from the yaw
  // rate and the compass), fusion-ekf within a metre (ranges), every odometry sample used.
  DriveOptions options;
  options.duration_s = 20.0;
  const Drive drive = make_drive(options);
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<io::Event> events;
  for (const auto& event : drive.events) {
    if (const auto* imu = std::get_if<io::ImuRecord>(&event)) {
      const double t = imu->t;
      events.emplace_back(io::OdometryRecord{
          t, drive.at(t).speed + 0.05 * gauss(rng),
          testing::yaw_rate(options, t) + options.gyro_sigma_radps * gauss(rng)});
    } else if (!std::holds_alternative<io::WheelRecord>(event)) {
      events.push_back(event);
    }
  }
  const std::size_t odometry = events_of_type<io::OdometryRecord>(events);
  YAML::Node config = YAML::Load("{initial: {sigma_position_m: 0.5, sigma_velocity_mps: 0.5}}");
  config["initial"]["position"].push_back(0.0);
  config["initial"]["position"].push_back(0.0);
  config["initial"]["yaw"] = options.yaw0_rad;
  config["initial"]["velocity"].push_back(options.v0_mps * std::cos(options.yaw0_rad));
  config["initial"]["velocity"].push_back(options.v0_mps * std::sin(options.yaw0_rad));
  struct Bound {
    const char* method;
    double rms_m;  // measured: dr 0.63 m, fusion-ekf and fukf 0.17 m
  };
  for (const Bound& bound : {Bound{"dr", 3.0}, Bound{"fusion-ekf", 1.0}, Bound{"fukf", 1.5}}) {
    auto estimator = make_estimator(bound.method, drive.context(), config);
    const auto output = run(*estimator, events);
    const double error = rms(position_errors(drive, output.estimates, 1.0));
    EXPECT_LT(error, bound.rms_m) << bound.method;
    ::testing::Test::RecordProperty(std::string(bound.method) + "_rms_m", std::to_string(error));
    EXPECT_EQ(count_of(output.summary.ignored, "sensor not used by this method"), 0u)
        << bound.method;
    EXPECT_GE(output.summary.events_used, odometry) << bound.method;
    EXPECT_EQ(output.summary.events_accounted(), events.size()) << bound.method;
  }
}

TEST(SongInputs, StartAtAGivenTime) {
  // GIVEN initial: {time_s: 5, position: truth at 5 s}; WHEN fusion-ekf runs; THEN every
  // event before 5 s is ignored ("before initial.time_s"), the first estimate is at 5 s and
  // the track is as accurate as a run started at 0.
  DriveOptions options;
  options.duration_s = 15.0;
  const Drive drive = make_drive(options);
  const Eigen::Vector2d p5 = drive.at(5.0).p;
  YAML::Node config;
  config["initial"]["time_s"] = 5.0;
  config["initial"]["position"].push_back(p5.x());
  config["initial"]["position"].push_back(p5.y());
  auto estimator = make_estimator("fusion-ekf", drive.context(), config);
  const auto output = run(*estimator, drive.events);
  const std::size_t before = static_cast<std::size_t>(
      std::count_if(drive.events.begin(), drive.events.end(),
                    [](const io::Event& e) { return io::event_time(e) < 5.0; }));
  EXPECT_EQ(count_of(output.summary.ignored, "before initial.time_s"), before);
  ASSERT_FALSE(output.estimates.empty());
  EXPECT_DOUBLE_EQ(output.estimates.front().t, 5.0);
  EXPECT_LT(rms(position_errors(drive, output.estimates, 8.0)), 1.0);
  EXPECT_THAT(
      [&] {
        (void)make_estimator("fusion-ekf", drive.context(),
                             YAML::Load("{initial: {time_s: .nan}}"));
      },
      ::testing::Throws<Error>());
}

TEST(SongInputs, AMethodThatCannotStartSaysWhy) {
  // GIVEN a drive without tags heard, without GNSS and without an initial state; WHEN dr,
  // fusion-ekf, fukf and multilateration run; THEN none emits an estimate and each summary
  // names what it lacked; with an initial position dr starts.
  DriveOptions options;
  options.duration_s = 5.0;
  const Drive drive = make_drive(options);
  std::vector<io::Event> events;
  for (const auto& event : drive.events) {
    if (!std::holds_alternative<io::RfidRecord>(event)) events.push_back(event);
  }
  for (const char* method : {"dr", "fusion-ekf", "fukf", "ukf", "rfid-ekf", "multilateration"}) {
    auto estimator = make_estimator(method, drive.context(), YAML::Node());
    const auto output = run(*estimator, events);
    EXPECT_TRUE(output.estimates.empty()) << method;
    EXPECT_THAT(output.summary.not_started_reason, ::testing::HasSubstr(method)) << method;
  }
  auto dr = make_estimator("dr", drive.context(), YAML::Load("{initial: {position: [0, 0]}}"));
  const auto output = run(*dr, events);
  EXPECT_FALSE(output.estimates.empty());
  EXPECT_TRUE(output.summary.not_started_reason.empty());
}

TEST(SongInputs, StartGnssWaitsForAFixAndIgnoresRangesForTheStart) {
  // GIVEN RFID throughout and GNSS fixes only from 6 s; WHEN fusion-ekf runs with
  // start: gnss; THEN it starts at the first fix, not from the earlier ranges.
  DriveOptions options;
  options.duration_s = 12.0;
  const Drive drive = make_drive(options);
  std::vector<io::Event> events = drive.events;
  for (const auto& event : with_gnss(drive, 1.0, 0.0, 6.0, 5)) {
    if (std::holds_alternative<io::GnssRecord>(event)) events.push_back(event);
  }
  std::stable_sort(events.begin(), events.end(), [](const io::Event& a, const io::Event& b) {
    return io::event_time(a) < io::event_time(b);
  });
  auto gnss_start =
      make_estimator("fusion-ekf", drive.context(), YAML::Load("{initial: {start: gnss}}"));
  const auto g = run(*gnss_start, events);
  ASSERT_FALSE(g.estimates.empty());
  EXPECT_GE(g.estimates.front().t, 6.0);
  auto automatic = make_estimator("fusion-ekf", drive.context(), YAML::Node());
  const auto a = run(*automatic, events);
  ASSERT_FALSE(a.estimates.empty());
  EXPECT_LT(a.estimates.front().t, 2.0);  // the first multilateration fix
  EXPECT_THAT(
      [&] {
        (void)make_estimator("fusion-ekf", drive.context(), YAML::Load("{initial: {start: gps}}"));
      },
      ::testing::ThrowsMessage<Error>(::testing::HasSubstr("auto, gnss, ranges")));
}

TEST(SongInputs, SensorSwitchesOfEveryFusionMethod) {
  // GIVEN the clean drive; WHEN each fusion method runs with use_compass: false (fukf
  // refused it before) and with use_imu: false; THEN every compass (IMU) event is ignored
  // under its switch's reason and the accounting sum holds.
  DriveOptions options;
  options.duration_s = 10.0;
  const Drive drive = make_drive(options);
  const std::size_t compass = events_of_type<io::CompassRecord>(drive.events);
  const std::size_t imu = events_of_type<io::ImuRecord>(drive.events);
  for (const char* method : {"fusion-ekf", "ukf", "fukf", "dr"}) {
    auto no_compass = make_estimator(method, drive.context(),
                                     YAML::Load("{use_compass: false, use_gnss: false}"));
    const auto c = run(*no_compass, drive.events);
    EXPECT_GE(count_of(c.summary.ignored, "compass not used by configuration"), compass - 10)
        << method;
    EXPECT_EQ(c.summary.events_accounted(), drive.events.size()) << method;
    auto no_imu = make_estimator(method, drive.context(), YAML::Load("{use_imu: false}"));
    const auto i = run(*no_imu, drive.events);
    EXPECT_EQ(count_of(i.summary.ignored, "imu not used by configuration"), imu) << method;
    EXPECT_FALSE(i.estimates.empty()) << method;
  }
  EXPECT_THROW((void)make_estimator("fukf", drive.context(), YAML::Load("{use_sonar: true}")),
               Error);
}

TEST(SongInputs, ReorderWindowRestoresLateReadings) {
  // GIVEN the drive with every RFID reading delivered 50 ms late (after the IMU samples of
  // the next 5 steps, as a receiver buffering packets would); WHEN fusion-ekf runs with
  // reorder_window_s 0.1; THEN the estimates equal those of the on-time stream exactly; with
  // no window the late readings are rejected as "time going backwards".
  DriveOptions options;
  options.duration_s = 10.0;
  const Drive drive = make_drive(options);
  std::vector<std::pair<double, io::Event>> arrival;
  for (std::size_t i = 0; i < drive.events.size(); ++i) {
    const io::Event& event = drive.events[i];
    const double t = io::event_time(event);
    const double delay = std::holds_alternative<io::RfidRecord>(event) ? 0.05 : 0.0;
    arrival.emplace_back(t + delay + 1e-9 * static_cast<double>(i) * 1e-6, event);
  }
  std::stable_sort(arrival.begin(), arrival.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<io::Event> late;
  for (const auto& [at, event] : arrival) late.push_back(event);
  const YAML::Node window = YAML::Load("{reorder_window_s: 0.1}");
  auto on_time = make_estimator("fusion-ekf", drive.context(), window);
  auto reordered = make_estimator("fusion-ekf", drive.context(), window);
  const auto a = run(*on_time, drive.events);
  const auto b = run(*reordered, late);
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (std::size_t i = 0; i < a.estimates.size(); ++i) {
    EXPECT_EQ(a.estimates[i].position, b.estimates[i].position) << "epoch " << i;
  }
  EXPECT_EQ(RunSummary::total(b.summary.rejected), 0u);
  auto no_window = make_estimator("fusion-ekf", drive.context(), YAML::Node());
  const auto c = run(*no_window, late);
  // Every reading but those of the last instant (nothing later overtakes them).
  const std::size_t at_end = static_cast<std::size_t>(
      std::count_if(drive.events.begin(), drive.events.end(), [&](const io::Event& e) {
        return std::holds_alternative<io::RfidRecord>(e) && io::event_time(e) >= options.duration_s;
      }));
  EXPECT_EQ(count_of(c.summary.rejected, "time going backwards"),
            events_of_type<io::RfidRecord>(drive.events) - at_end);
  EXPECT_THROW(
      (void)make_estimator("fusion-ekf", drive.context(), YAML::Load("{reorder_window_s: -1}")),
      Error);
}

}  // namespace
}  // namespace tagnav::estimators
