// The event stream is a stable k-way merge: time order, ties broken imu < wheel < compass <
// rfid, file order within a sensor, every record exactly once, and references, not copies.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "io_test_util.hpp"
#include "tagnav/io/event_stream.hpp"

namespace tagnav::io {
namespace {

using Key = std::tuple<double, int, std::size_t>;  // (t, sensor order, index in its vector)

std::vector<Key> keys_of(const Dataset& d) {
  std::vector<Key> keys;
  for (const EventRef event : EventStream(d)) {
    keys.emplace_back(event.t(), static_cast<int>(event.sensor()), event.index());
  }
  return keys;
}

TEST(EventStream, EmptyDatasetHasNoEvents) {
  const Dataset d;
  const EventStream stream(d);
  EXPECT_EQ(stream.size(), 0U);
  EXPECT_TRUE(stream.begin() == stream.end());
}

TEST(EventStream, HandWorkedOrderWithTies) {
  Dataset d;
  d.imu = {{0.0, {}, {}}, {1.0, {}, {}}, {2.0, {}, {}}};
  d.wheel = {{1.0, 5.0}, {1.5, 5.0}};
  d.compass = {{0.5, 0.1}, {1.0, 0.2}};
  d.rfid = {{1.0, 0, 7, -60}, {1.0, 1, 7, -61}, {2.0, 0, 8, -70}};
  d.odometry = {{1.0, 5.0, 0.0}};
  d.gnss = {{1.0, Eigen::Vector3d::Zero(), 2.0, 0.0, std::nullopt, std::nullopt}};
  d.ranges = {{0.5, 0, 7, 3.0, 0.1}, {1.0, 0, 7, 3.1, 0.1}};
  // At t = 1 all seven sensors tie: imu, odometry, wheel, compass, gnss, range, then both rfid
  // rows in file order.
  constexpr int imu = 0, odo = 1, wheel = 2, compass = 3, gnss = 4, range = 5, rfid = 6;
  const std::vector<Key> expected{
      {0.0, imu, 0},   {0.5, compass, 0}, {0.5, range, 0}, {1.0, imu, 1},   {1.0, odo, 0},
      {1.0, wheel, 0}, {1.0, compass, 1}, {1.0, gnss, 0},  {1.0, range, 1}, {1.0, rfid, 0},
      {1.0, rfid, 1},  {1.5, wheel, 1},   {2.0, imu, 2},   {2.0, rfid, 2}};
  EXPECT_EQ(keys_of(d), expected);
  EXPECT_EQ(EventStream(d).size(), expected.size());
}

TEST(EventStream, TimeSpanIsTheFirstAndLastEventTime) {
  Dataset d;
  EXPECT_EQ(EventStream(d).time_span(), (std::pair<double, double>{0.0, 0.0}));
  d.wheel = {{1.0, 5.0}, {1.5, 5.0}};
  d.compass = {{0.5, 0.1}, {1.0, 0.2}};
  d.rfid = {{1.0, 0, 7, -60}, {2.5, 1, 7, -61}};
  d.odometry = {{0.25, 5.0, 0.0}};
  double first = 0.0, last = 0.0;
  bool any = false;
  for (const EventRef event : EventStream(d)) {
    if (!any) first = event.t();
    last = event.t();
    any = true;
  }
  EXPECT_EQ(EventStream(d).time_span(), (std::pair<double, double>{first, last}));
  EXPECT_EQ(first, 0.25);
  EXPECT_EQ(last, 2.5);
}

TEST(EventStream, RandomDatasetsMatchAStableSort) {
  std::mt19937_64 rng(20261214);  // fixed seed: reproducible
  // Times on a coarse grid so that ties across and within sensors are frequent.
  std::uniform_int_distribution<int> tick(0, 40);
  std::uniform_int_distribution<int> count(0, 60);
  for (int trial = 0; trial < 50; ++trial) {
    Dataset d;
    auto times = [&] {
      std::vector<double> t(static_cast<std::size_t>(count(rng)));
      for (auto& x : t) x = 0.25 * tick(rng);
      std::sort(t.begin(), t.end());
      return t;
    };
    for (double t : times()) d.imu.push_back({t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    for (double t : times()) d.wheel.push_back({t, 0.0});
    for (double t : times()) d.compass.push_back({t, 0.0});
    for (double t : times()) d.rfid.push_back({t, 0, 1, -50});
    std::vector<Key> expected;
    for (std::size_t i = 0; i < d.imu.size(); ++i) expected.emplace_back(d.imu[i].t, 0, i);
    for (std::size_t i = 0; i < d.wheel.size(); ++i) expected.emplace_back(d.wheel[i].t, 2, i);
    for (std::size_t i = 0; i < d.compass.size(); ++i) expected.emplace_back(d.compass[i].t, 3, i);
    for (std::size_t i = 0; i < d.rfid.size(); ++i) expected.emplace_back(d.rfid[i].t, 6, i);
    std::sort(expected.begin(), expected.end());  // (t, sensor, index) is the documented order
    ASSERT_EQ(keys_of(d), expected) << "trial " << trial;
  }
}

template <class Record>
std::vector<double> times_of(const std::vector<Record>& records) {
  std::vector<double> t;
  for (const auto& r : records) t.push_back(r.t);
  return t;
}

// Unsorted or NaN times (read_dataset refuses them, a hand-built Dataset may hold them): the
// merge still emits every record once, by the documented rule applied to the heads — the
// first sensor in enum order with records left is the candidate, a later one replaces it
// only when its head time is strictly smaller (a NaN head is never smaller, and a NaN
// candidate is never beaten). The reference here reads every head afresh per step.
TEST(EventStream, NanAndUnsortedTimesFollowTheHeadRule) {
  std::mt19937_64 rng(20261217);  // fixed seed: reproducible
  std::uniform_int_distribution<int> tick(0, 8);
  std::uniform_int_distribution<int> count(0, 12);
  std::bernoulli_distribution nan(0.2);
  for (int trial = 0; trial < 200; ++trial) {
    Dataset d;
    auto time = [&] { return nan(rng) ? std::nan("") : 0.5 * tick(rng); };
    for (int i = count(rng); i > 0; --i)
      d.imu.push_back({time(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    for (int i = count(rng); i > 0; --i) d.odometry.push_back({time(), 1.0, 0.0});
    for (int i = count(rng); i > 0; --i) d.compass.push_back({time(), 0.0});
    for (int i = count(rng); i > 0; --i) d.rfid.push_back({time(), 0, 1, -50});
    // Head times per sensor, indexed by Sensor (wheel, gnss and range left empty).
    const std::vector<std::vector<double>> heads = {
        times_of(d.imu), times_of(d.odometry), {}, times_of(d.compass), {}, {}, times_of(d.rfid)};
    std::vector<std::pair<int, std::size_t>> expected;
    std::vector<std::size_t> next(heads.size(), 0);
    while (true) {
      int best = -1;
      for (int s = 0; s < static_cast<int>(heads.size()); ++s) {
        const auto u = static_cast<std::size_t>(s);
        if (next[u] >= heads[u].size()) continue;
        if (best < 0 ||
            heads[u][next[u]] <
                heads[static_cast<std::size_t>(best)][next[static_cast<std::size_t>(best)]])
          best = s;
      }
      if (best < 0) break;
      expected.emplace_back(best, next[static_cast<std::size_t>(best)]++);
    }
    std::vector<std::pair<int, std::size_t>> actual;
    for (const EventRef event : EventStream(d)) {
      actual.emplace_back(static_cast<int>(event.sensor()), event.index());
    }
    ASSERT_EQ(actual, expected) << "trial " << trial;
  }
}

TEST(EventStream, YieldsReferencesIntoTheDataset) {
  const Dataset d = test::example_dataset();
  std::size_t seen = 0;
  for (const EventRef event : EventStream(d)) {
    ++seen;
    switch (event.sensor()) {
      case Sensor::kImu:
        EXPECT_EQ(&event.imu(), &d.imu[event.index()]);
        break;
      case Sensor::kWheel:
        EXPECT_EQ(&event.wheel(), &d.wheel[event.index()]);
        break;
      case Sensor::kCompass:
        EXPECT_EQ(&event.compass(), &d.compass[event.index()]);
        break;
      case Sensor::kRfid:
        EXPECT_EQ(&event.rfid(), &d.rfid[event.index()]);
        break;
      case Sensor::kRange:
        EXPECT_EQ(&event.range(), &d.ranges[event.index()]);
        break;
      case Sensor::kGnss:
        EXPECT_EQ(&event.gnss(), &d.gnss[event.index()]);
        break;
      case Sensor::kOdometry:
        EXPECT_EQ(&event.odometry(), &d.odometry[event.index()]);
        break;
    }
  }
  EXPECT_EQ(seen, d.imu.size() + d.wheel.size() + d.compass.size() + d.rfid.size());
}

TEST(EventStream, WrongAccessorIsAnInternalError) {
  Dataset d;
  d.wheel = {{0.0, 1.0}};
  const EventRef event = *EventStream(d).begin();
  EXPECT_THROW((void)event.imu(), InternalError);
  EXPECT_EQ(event.wheel().speed, 1.0);
}

TEST(EventStream, ToEventAndForEachAgree) {
  const Dataset d = test::example_dataset();
  std::vector<double> from_refs, from_callback;
  for (const EventRef event : EventStream(d)) from_refs.push_back(event_time(event.to_event()));
  for_each_event(d, [&](const auto& record) { from_callback.push_back(record.t); });
  EXPECT_EQ(from_refs, from_callback);
  EXPECT_TRUE(std::is_sorted(from_refs.begin(), from_refs.end()));
  const Event first = (*EventStream(d).begin()).to_event();
  EXPECT_TRUE(std::holds_alternative<ImuRecord>(first));  // imu and compass tie at t = 0
}

TEST(EventStream, SensorNames) {
  EXPECT_EQ(to_string(Sensor::kImu), "imu");
  EXPECT_EQ(to_string(Sensor::kWheel), "wheel");
  EXPECT_EQ(to_string(Sensor::kCompass), "compass");
  EXPECT_EQ(to_string(Sensor::kRfid), "rfid");
}

}  // namespace
}  // namespace tagnav::io
