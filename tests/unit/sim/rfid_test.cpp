// RFID reception process: the received-signal count saturates with tag density (T Fig. 8),
// readings respect range and sensitivity, faults are injected as configured, determinism.
#include "tagnav/sim/rfid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/centreline.hpp"
#include "tagnav/sim/profiles.hpp"
#include "tagnav/site/layout.hpp"

namespace tagnav::sim {
namespace {

struct Course {
  Centreline centreline;
  geo::Road road;
  Trajectory trajectory;
  explicit Course(double speed_mps = 8.0, double duration_s = 30.0)
      : centreline(spec()),
        road(centreline.road_spec({3.5}, 0.0)),
        trajectory(centreline, motion(speed_mps, duration_s)) {}
  static CentrelineSpec spec() {
    CentrelineSpec s;
    s.segments = {{400.0, 0.0, 0.0}};
    return s;
  }
  static MotionSpec motion(double speed_mps, double duration_s) {
    MotionSpec m;
    m.start_station_m = 80.0;
    m.initial_speed_mps = speed_mps;
    m.duration_s = duration_s;
    return m;
  }
  [[nodiscard]] site::TagDatabase tags(double spacing_m) const {
    site::BoundaryLayoutOptions options;
    options.spacing_m = spacing_m;
    options.boundaries = site::BoundarySet::kEdges;
    return site::TagDatabase(site::boundary_layout(road, options));
  }
};

const std::vector<Eigen::Vector3d> kEightAntennas = {
    {1.75, 0.75, 0.5}, {1.75, -0.75, 0.5}, {-1.75, -0.75, 0.5}, {-1.75, 0.75, 0.5},
    {1.75, 0.0, 0.5},  {0.0, -0.75, 0.5},  {-1.75, 0.0, 0.5},   {0.0, 0.75, 0.5}};

TEST(Rfid, ReadingsRespectRangeSensitivityAndOrder) {
  const Course course;
  const auto tags = course.tags(2.0);
  const ChannelOptions options = channel_profile(Profile::kTogashi);
  RfidStats stats;
  const auto records =
      simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, options, 4, &stats);
  ASSERT_FALSE(records.empty());
  EXPECT_EQ(stats.transmitted, stats.not_heard + stats.collided + stats.outage + stats.received);
  EXPECT_EQ(stats.readings, records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const auto& r = records[i];
    if (i > 0) {
      EXPECT_LE(records[i - 1].t, r.t);
    }
    EXPECT_GE(r.rssi, options.sensitivity_dbm - 0.5);  // quantised to 1 dB
    EXPECT_LE(r.rssi, 0.0);
    const TruthState truth = course.trajectory.at(r.t);
    const Eigen::Vector3d antenna =
        truth.position_enu + truth.rotation_body_to_enu() * kEightAntennas[r.antenna];
    EXPECT_LE((antenna - tags.find(r.tag_id)->position_enu).norm(), options.max_range_m + 1e-9);
  }
}

TEST(Rfid, ReceivedCountSaturatesWithDensity) {
  // GIVEN T's hardware (3 s transmit interval, packet air time, capture) and 8 antennas
  const Course course(8.0, 15.0);
  const ChannelOptions options = channel_profile(Profile::kTogashi);
  // WHEN the tag spacing shrinks from 20 m to 0.25 m (T Table IV)
  std::map<double, double> per_window;  // readings per 3 s window (one T_tx)
  for (const double spacing : {20.0, 5.0, 2.0, 1.0, 0.5, 0.25}) {
    RfidStats stats;
    const auto records = simulate_rfid(course.trajectory, course.road, course.tags(spacing),
                                       kEightAntennas, options, 9, &stats);
    per_window[spacing] =
        static_cast<double>(stats.received) / (course.trajectory.duration_s() / 3.0);
  }
  // THEN the count first grows with density, then saturates: 4x the tags from 1 m to 0.25 m
  // gives far less than 4x the decoded packets (collisions eat the offered load).
  EXPECT_GT(per_window[5.0], 2.0 * per_window[20.0]);
  EXPECT_GT(per_window[2.0], 1.5 * per_window[5.0]);
  EXPECT_LT(per_window[0.25], 1.6 * per_window[1.0]);
  EXPECT_LT(per_window[0.25], 1.3 * per_window[0.5]);
}

TEST(Rfid, PureAlohaCollapsesAtHighLoad) {
  const Course course(8.0, 15.0);
  ChannelOptions options = channel_profile(Profile::kTogashi);
  options.capture_threshold_db = std::numeric_limits<double>::infinity();
  options.air_time_s = 0.02;
  RfidStats sparse, dense;
  (void)simulate_rfid(course.trajectory, course.road, course.tags(2.0), kEightAntennas, options, 9,
                      &sparse);
  (void)simulate_rfid(course.trajectory, course.road, course.tags(0.25), kEightAntennas, options, 9,
                      &dense);
  // ~320 tags in range / 3 s x 20 ms: G ~ 2 at 0.25 m, so e^-2G ~ 2 % get through.
  EXPECT_LT(dense.received, sparse.received);
  EXPECT_GT(static_cast<double>(dense.collided) / static_cast<double>(dense.transmitted), 0.8);
}

TEST(Rfid, FaultsAreInjectedAsConfigured) {
  const Course course;
  const auto tags = course.tags(1.0);
  ChannelOptions options = channel_profile(Profile::kTogashi);
  options.dead_tag_fraction = 0.2;
  options.outlier_probability = 0.05;
  options.outages = {{10.0, 3.0}};
  RfidStats stats;
  const auto records =
      simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, options, 5, &stats);
  // Dead tags: binomial(802, 0.2), standard deviation 11.
  EXPECT_NEAR(static_cast<double>(stats.dead_tags), 0.2 * static_cast<double>(tags.size()),
              4.0 * 11.4);
  for (const auto& r : records) {
    EXPECT_FALSE(tag_is_dead(options, 5, r.tag_id));
    EXPECT_FALSE(r.t > 10.0 && r.t - options.air_time_s < 13.0) << r.t;  // outage [10, 13] s
  }
  EXPECT_GT(stats.outage, 0U);
  EXPECT_NEAR(static_cast<double>(stats.outliers) / static_cast<double>(stats.readings), 0.05,
              0.01);
}

TEST(Rfid, OutlierOffsetShiftsEveryOutlierByExactlyThatMuch) {
  // GIVEN the same drive and seed without outliers and with every reading an outlier of
  // offset +20 dB and no spread (quantisation off, so the shift is not rounded)
  const Course course(8.0, 10.0);
  const auto tags = course.tags(2.0);
  ChannelOptions clean = channel_profile(Profile::kTogashi);
  clean.quantisation_step = 0.0;
  ChannelOptions shifted = clean;
  shifted.outlier_probability = 1.0;
  shifted.outlier_sigma_db = 0.0;
  shifted.outlier_offset_db = 20.0;
  RfidStats stats;
  const auto a = simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, clean, 3);
  const auto b =
      simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, shifted, 3, &stats);
  // THEN the same packets are read (outliers are applied after the sensitivity test) and each
  // reads 20 dB stronger
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(stats.outliers, b.size());
  constexpr double kDbRoundOffTol = 1e-9;  // one addition on values of order 100 dB
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].tag_id, b[i].tag_id);
    EXPECT_NEAR(b[i].rssi - a[i].rssi, 20.0, kDbRoundOffTol);
  }
  // and the offset is validated
  shifted.outlier_offset_db = 150.0;
  EXPECT_THROW(shifted.validate(), Error);
}

TEST(Rfid, SameSeedSameReadingsOtherSeedOtherReadings) {
  const Course course(10.0, 10.0);
  const auto tags = course.tags(1.0);
  const ChannelOptions options = channel_profile(Profile::kTogashi);
  const auto a = simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, options, 1);
  const auto b = simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, options, 1);
  const auto c = simulate_rfid(course.trajectory, course.road, tags, kEightAntennas, options, 2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].tag_id, b[i].tag_id);
    EXPECT_EQ(a[i].rssi, b[i].rssi);
  }
  bool differs = a.size() != c.size();
  for (std::size_t i = 0; !differs && i < a.size(); ++i)
    differs = a[i].t != c[i].t || a[i].rssi != c[i].rssi;
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace tagnav::sim
