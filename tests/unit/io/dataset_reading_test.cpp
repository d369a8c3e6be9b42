// The event stream over a growing IMU feed and io::DatasetReading (`tagnav locate` estimates
// while imu.csv is still being parsed, docs/performance.md "Session 11"): the same events in
// the same order as the complete dataset's stream, the same dataset, and exactly
// read_dataset_inputs' report when a file is broken.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_reading.hpp"
#include "tagnav/io/event_stream.hpp"
#include "tagnav/io/record_feed.hpp"

namespace tagnav::io {
namespace {

using test::example_dataset;
using test::imu_rows;
using test::ScratchDir;

// What the consumer sees of one event: sensor, index in its vector, the time's bits and, for
// the IMU, the record's six values (the other records are the datasets' own, equal copies).
struct Seen {
  int sensor = 0;
  std::size_t index = 0;
  std::uint64_t t_bits = 0;
  std::array<double, 6> imu{};
  friend bool operator==(const Seen&, const Seen&) = default;
};

void PrintTo(const Seen& s, std::ostream* os) {
  double t = 0.0;
  std::memcpy(&t, &s.t_bits, sizeof t);
  *os << "(" << to_string(static_cast<Sensor>(s.sensor)) << " #" << s.index << " t=" << t << ")";
}

std::uint64_t bits(double x) {
  std::uint64_t b = 0;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

Seen seen_of_one(const EventRef& event) {
  Seen s;
  s.sensor = static_cast<int>(event.sensor());
  s.index = event.index();
  s.t_bits = bits(event.t());
  if (event.sensor() == Sensor::kImu) {
    const ImuRecord& r = event.imu();
    s.imu = {r.accel.x(), r.accel.y(), r.accel.z(), r.gyro.x(), r.gyro.y(), r.gyro.z()};
  }
  return s;
}

std::vector<Seen> seen_of(const EventStream& stream) {
  std::vector<Seen> out;
  for (const EventRef event : stream) out.push_back(seen_of_one(event));
  return out;
}

// Copies `records` into `storage` (reserved once, so it never moves) on its own thread,
// publishing every `every` records and yielding after each publication so that the consumer
// catches up and has to wait; closes the feed at the end.
class Producer {
 public:
  Producer(const std::vector<ImuRecord>& records, std::size_t every, RecordFeed<ImuRecord>& feed,
           std::vector<ImuRecord>& storage)
      : thread_([&records, every, &feed, &storage] {
          storage.reserve(records.size() + 1);
          feed.attach(storage.data(), storage.capacity());
          for (const ImuRecord& r : records) {
            storage.push_back(r);
            if (storage.size() % every == 0) {
              feed.publish(storage.size());
              std::this_thread::yield();
            }
          }
          feed.close(storage.size());
        }) {}
  ~Producer() { thread_.join(); }
  Producer(const Producer&) = delete;
  Producer& operator=(const Producer&) = delete;

 private:
  std::thread thread_;
};

Dataset random_dataset(std::mt19937_64& rng, bool with_nan) {
  // Times on a coarse grid so that ties across and within sensors are frequent; NaN and
  // unsorted times (a hand-built dataset may hold them) follow the head rule either way.
  std::uniform_int_distribution<int> tick(0, 30);
  std::uniform_int_distribution<int> count(0, 80);
  std::bernoulli_distribution nan(0.1);
  auto times = [&] {
    std::vector<double> t(static_cast<std::size_t>(count(rng)));
    for (auto& x : t) x = 0.25 * tick(rng);
    std::sort(t.begin(), t.end());
    if (with_nan) {
      for (auto& x : t) {
        if (nan(rng)) x = std::nan("");
      }
    }
    return t;
  };
  Dataset d;
  int i = 0;
  for (double t : times()) {
    d.imu.push_back({t, Eigen::Vector3d(0.1 * i, -0.2, 9.8), Eigen::Vector3d(0, 0, 1e-3 * i)});
    ++i;
  }
  for (double t : times()) d.wheel.push_back({t, 1.0});
  for (double t : times()) d.compass.push_back({t, 0.0});
  for (double t : times()) d.rfid.push_back({t, 0, 1, -50});
  for (double t : times()) d.odometry.push_back({t, 1.0, 0.0});
  return d;
}

TEST(GrowingImuStream, GivesTheCompleteStreamsEventsInTheSameOrder) {
  std::mt19937_64 rng(20261217);  // fixed seed: reproducible
  for (int trial = 0; trial < 60; ++trial) {
    const Dataset complete = random_dataset(rng, trial % 3 == 2);
    // The stream over the feed must not look at dataset.imu: give it a dataset without it.
    Dataset others = complete;
    others.imu.clear();
    const std::vector<Seen> expected = seen_of(EventStream(complete));
    for (const std::size_t every : {std::size_t{1}, std::size_t{3}, std::size_t{1000}}) {
      RecordFeed<ImuRecord> feed;
      std::vector<ImuRecord> storage;
      std::vector<Seen> actual;
      {
        const Producer producer(complete.imu, every, feed, storage);
        actual = seen_of(EventStream(others, feed));
      }
      ASSERT_EQ(actual, expected) << "trial " << trial << ", published every " << every;
      // The IMU records are the producer's, read in place.
      for (const EventRef event : EventStream(others, feed)) {
        if (event.sensor() == Sensor::kImu) {
          EXPECT_EQ(&event.imu(), &storage[event.index()]);
        }
      }
    }
  }
}

TEST(GrowingImuStream, ClosedFeedsAndTheirSizeAndTimeSpan) {
  Dataset d;
  d.wheel = {{1.0, 5.0}, {1.5, 5.0}};
  d.compass = {{0.5, 0.1}};
  {
    // No IMU at all: closed with nothing published, never attached.
    RecordFeed<ImuRecord> feed;
    feed.close(0);
    EXPECT_EQ(seen_of(EventStream(d, feed)), seen_of(EventStream(d)));
    EXPECT_EQ(EventStream(d, feed).size(), 3U);
    EXPECT_EQ(EventStream(d, feed).time_span(), (std::pair<double, double>{0.5, 1.5}));
  }
  // IMU records only, and the IMU first and last in time.
  const Eigen::Vector3d a(0.1, -0.2, 9.8), w(0.0, 0.0, 0.01);  // values compared, so set
  const std::vector<ImuRecord> imu{{0.25, a, w}, {1.0, a, w}, {2.0, a, w}};
  for (const bool imu_only : {true, false}) {
    Dataset complete = imu_only ? Dataset{} : d;
    complete.imu = imu;
    const Dataset others = imu_only ? Dataset{} : d;
    RecordFeed<ImuRecord> feed;
    std::vector<ImuRecord> storage;
    {
      const Producer producer(imu, 1, feed, storage);
      EXPECT_EQ(seen_of(EventStream(others, feed)), seen_of(EventStream(complete)));
    }
    EXPECT_EQ(EventStream(others, feed).size(), EventStream(complete).size());
    EXPECT_EQ(EventStream(others, feed).time_span(), EventStream(complete).time_span());
  }
}

TEST(GrowingImuStream, AnOpenFeedCountsItsCapacityInTheSize) {
  Dataset d;
  d.wheel = {{1.0, 5.0}};
  RecordFeed<ImuRecord> feed;
  std::vector<ImuRecord> storage;
  storage.reserve(10);
  feed.attach(storage.data(), storage.capacity());
  storage.push_back({0.5, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  feed.publish(1);
  EXPECT_EQ(EventStream(d, feed).size(), 1U + storage.capacity());  // an upper bound
  EXPECT_EQ(EventStream(d, feed).time_span(), (std::pair<double, double>{0.5, 1.0}));
  feed.close(1);
  EXPECT_EQ(EventStream(d, feed).size(), 2U);
}

TEST(GrowingImuStream, AFailedFeedEndsTheStreamWithAPrefixOfTheCompleteOne) {
  std::mt19937_64 rng(20261218);  // fixed seed: reproducible
  int cut = 0;                    // trials whose stream the failure shortened
  for (int trial = 0; trial < 20; ++trial) {
    const Dataset complete = random_dataset(rng, false);
    Dataset others = complete;
    others.imu.clear();
    const std::vector<Seen> expected = seen_of(EventStream(complete));
    RecordFeed<ImuRecord> feed;
    const std::vector<ImuRecord> storage = complete.imu;
    feed.attach(storage.data(), storage.capacity());
    // Everything published and closed (this thread plays the producer too, so the stream
    // must never wait); then, half-way through, the producer reports broken input (the
    // dataset will be refused): the stream stops at the latest when it next advances past an
    // IMU record (the head it has read already may still come out).
    feed.close(storage.size());
    const std::size_t fail_at = expected.size() / 2;
    std::vector<Seen> actual;
    std::size_t imu_after_failure = 0;
    const EventStream stream(others, feed);
    for (auto it = stream.begin(); it != stream.end(); ++it) {
      if (actual.size() == fail_at) feed.fail();
      if (actual.size() > fail_at && (*it).sensor() == Sensor::kImu) ++imu_after_failure;
      actual.push_back(seen_of_one(*it));
    }
    ASSERT_LE(actual.size(), expected.size());
    EXPECT_TRUE(std::equal(actual.begin(), actual.end(), expected.begin())) << "trial " << trial;
    EXPECT_GE(actual.size(), std::min(fail_at + 1, expected.size())) << "trial " << trial;
    // At most the IMU head read before the failure, and then nothing.
    EXPECT_LE(imu_after_failure, 1U) << "trial " << trial;
    if (imu_after_failure == 1) {
      EXPECT_EQ(actual.back().sensor, static_cast<int>(Sensor::kImu)) << "trial " << trial;
    }
    cut += actual.size() < expected.size() ? 1 : 0;
    // The failure stays: a new stream over the feed is empty.
    EXPECT_TRUE(feed.available().failed && feed.available().closed);
    EXPECT_TRUE(seen_of(EventStream(others, feed)).empty());
  }
  EXPECT_GE(cut, 15);  // all but trials whose IMU ran out before the half-way point
}

// The read paths compared: on the caller's thread (small file, the default threshold), and
// on the second thread publishing every row, every 7 rows and at the default pace; then with
// wheel.csv on a thread of its own too (beside the IMU's, and with imu.csv on the caller's),
// and with wheel.csv parsed in turn with imu.csv on its thread (a machine with fewer cores
// than wheel_thread_min_cores).
constexpr unsigned kNoCoreCount = std::numeric_limits<unsigned>::max();

std::vector<DatasetReadingOptions> reading_paths() {
  constexpr std::size_t kPace = DatasetReadingOptions{}.publish_rows;
  constexpr std::size_t kImuMin = DatasetReadingOptions{}.imu_thread_min_bytes;
  return {DatasetReadingOptions{},
          DatasetReadingOptions{0, 1},
          DatasetReadingOptions{0, 7},
          DatasetReadingOptions{0, kPace},
          DatasetReadingOptions{0, 1, 0, 0},
          DatasetReadingOptions{0, 7, 0, 0},
          DatasetReadingOptions{kImuMin, kPace, 0, 0},
          DatasetReadingOptions{0, 1, 0, kNoCoreCount},
          DatasetReadingOptions{0, 7, 0, kNoCoreCount},
          DatasetReadingOptions{kImuMin, kPace, 0, kNoCoreCount}};
}

// Where a small test dataset's wheel.csv is parsed with these options.
enum class WheelPath { kCaller, kOwnThread, kImuThread };
WheelPath wheel_path(const DatasetReadingOptions& o) {
  if (o.wheel_thread_min_bytes > 0) return WheelPath::kCaller;  // the tests' files are small
  if (std::thread::hardware_concurrency() >= o.wheel_thread_min_cores) return WheelPath::kOwnThread;
  // The tests' imu.csv is small too: on the IMU's thread only when that threshold is 0.
  return o.imu_thread_min_bytes == 0 ? WheelPath::kImuThread : WheelPath::kCaller;
}

std::string describe(const DatasetReadingOptions& o) {
  const WheelPath wheel = wheel_path(o);
  return "IMU thread from " + std::to_string(o.imu_thread_min_bytes) +
         " bytes, wheel thread from " + std::to_string(o.wheel_thread_min_bytes) + " bytes and " +
         std::to_string(o.wheel_thread_min_cores) + " cores (wheel.csv " +
         (wheel == WheelPath::kCaller      ? "on the caller's thread"
          : wheel == WheelPath::kOwnThread ? "on its own thread"
                                           : "in turn with imu.csv") +
         "), published every " + std::to_string(o.publish_rows) + " rows";
}

// Every file of a dataset as the deterministic writer prints it: equal texts, equal data.
std::vector<std::string> files_of(const Dataset& d, const ScratchDir& scratch,
                                  const std::string& name) {
  const std::string directory = scratch.file(name);
  write_dataset(d, directory);
  std::vector<std::string> texts;
  for (const char* file : {"dataset.yaml", "tags.csv", "imu.csv", "wheel.csv", "compass.csv",
                           "rfid.csv", "groundtruth.csv"}) {
    const std::string path = directory + "/" + file;
    texts.push_back(std::filesystem::exists(path) ? test::read_text(path) : "(absent)");
  }
  return texts;
}

TEST(DatasetReading, GivesTheEventsAndTheDatasetOfReadDatasetInputs) {
  ScratchDir dir, out;
  Dataset original = example_dataset();
  original.imu = imu_rows(3000);
  write_dataset(original, dir.str());
  const Dataset inputs = read_dataset_inputs(dir.str());
  const std::vector<Seen> expected = seen_of(EventStream(inputs));
  const std::vector<std::string> expected_files = files_of(inputs, out, "inputs");
  int n = 0;
  for (const DatasetReadingOptions& options : reading_paths()) {
    DatasetReading reading(dir.str(), options);
    EXPECT_FALSE(reading.failed_so_far()) << describe(options);
    // Consumed while imu.csv is parsed, as `tagnav locate` does, then finished.
    EXPECT_EQ(seen_of(reading.events()), expected) << describe(options);
    const Dataset& read = reading.finish();
    EXPECT_EQ(&read, &reading.dataset());
    EXPECT_EQ(files_of(read, out, "read" + std::to_string(n++)), expected_files)
        << describe(options);
    // The IMU and wheel events point into the finished dataset's vectors (they never moved).
    for (const EventRef event : reading.events()) {
      if (event.sensor() == Sensor::kImu) {
        ASSERT_EQ(&event.imu(), &read.imu[event.index()]);
      }
      if (event.sensor() == Sensor::kWheel) {
        ASSERT_EQ(&event.wheel(), &read.wheel[event.index()]);
      }
    }
  }
}

// The issues of read_dataset_inputs' Error, as text (file:line: field: message).
std::vector<std::string> issues_of(const Error& e) {
  std::vector<std::string> out;
  for (const auto& issue : e.issues()) out.push_back(issue.to_string());
  return out;
}

std::vector<std::string> inputs_errors(const std::string& directory) {
  try {
    (void)read_dataset_inputs(directory);
  } catch (const Error& e) {
    return issues_of(e);
  }
  return {};
}

// Reads `directory` as `tagnav locate` does (every event consumed, then finish()) and returns
// finish()'s issues; empty when it did not throw.
std::vector<std::string> reading_errors(const std::string& directory,
                                        const DatasetReadingOptions& options, bool consume = true) {
  DatasetReading reading(directory, options);
  std::size_t events = 0;
  if (consume) {
    for (const EventRef event : reading.events()) events += event.sensor() == Sensor::kImu ? 1 : 0;
  }
  (void)events;
  std::vector<std::string> first, second;
  try {
    (void)reading.finish();
  } catch (const Error& e) {
    first = issues_of(e);
  }
  try {
    (void)reading.finish();  // a second call throws the same
  } catch (const Error& e) {
    second = issues_of(e);
  }
  EXPECT_EQ(first, second);
  return first;
}

TEST(DatasetReading, AnImuErrorGivesReadDatasetInputsReport) {
  ScratchDir dir;
  Dataset original = example_dataset();
  constexpr int kRows = 2000;
  original.imu = imu_rows(kRows);
  write_dataset(original, dir.str());
  const std::string imu_file = dir.file("imu.csv");
  const std::string clean = test::read_text(imu_file);
  struct Variant {
    std::string what;
    std::size_t line;  // 1-based line replaced (line 2 is the first data row)
    std::string row;
  };
  const std::vector<Variant> variants{
      {"bad number in the first row", 2, "0.3,0,0,9.8,0,0,nope"},
      {"bad number mid-file", kRows / 2, "5,0,0,9.8,0,0,nope"},
      {"time step back mid-file", kRows / 2, "0.001,0,0,9.8,0,0,0"},
      {"implausible value in the last row", kRows + 1, "1e3,0,0,9.8,0,0,99"},
      {"short row", 777, "1,2,3"},
  };
  for (const Variant& v : variants) {
    test::write_text(imu_file, clean);
    test::replace_line(imu_file, v.line, v.row);
    const std::vector<std::string> expected = inputs_errors(dir.str());
    ASSERT_FALSE(expected.empty()) << v.what;
    EXPECT_THAT(expected.front(), ::testing::HasSubstr(":" + std::to_string(v.line) + ":"))
        << v.what;
    for (const DatasetReadingOptions& options : reading_paths()) {
      EXPECT_EQ(reading_errors(dir.str(), options), expected)
          << v.what << ", " << describe(options);
    }
  }
  // The last row cut short without its newline (a copy interrupted mid-write), and 120 bad
  // rows (the per-file cap of 50 and its "... N more" line).
  test::write_text(imu_file, clean.substr(0, clean.size() - 9));
  std::vector<std::string> expected = inputs_errors(dir.str());
  ASSERT_EQ(expected.size(), 1U);
  EXPECT_THAT(expected.front(), ::testing::HasSubstr(":" + std::to_string(kRows + 1) + ":"));
  for (const DatasetReadingOptions& options : reading_paths())
    EXPECT_EQ(reading_errors(dir.str(), options), expected) << "truncated, " << describe(options);
  test::write_text(imu_file, clean);
  for (std::size_t line = 100; line < 220; ++line)
    test::replace_line(imu_file, line, "1,0,0,9.8,0,0,x");
  expected = inputs_errors(dir.str());
  ASSERT_EQ(expected.size(), kMaxIssuesPerFile + 1);
  for (const DatasetReadingOptions& options : reading_paths()) {
    EXPECT_EQ(reading_errors(dir.str(), options), expected)
        << "120 bad rows, " << describe(options);
    EXPECT_EQ(reading_errors(dir.str(), options, /*consume=*/false), expected)
        << "not consumed, " << describe(options);
  }
}

TEST(DatasetReading, ErrorsInTheOtherFilesAreKnownFirstAndReportedInFileOrder) {
  ScratchDir dir;
  Dataset original = example_dataset();
  original.imu = imu_rows(500);
  write_dataset(original, dir.str());
  test::replace_line(dir.file("wheel.csv"), 3, "0.02,fast");
  test::replace_line(dir.file("imu.csv"), 300, "1,0,0,9.8,0,0,x");
  const std::vector<std::string> expected = inputs_errors(dir.str());
  ASSERT_EQ(expected.size(), 2U);
  EXPECT_THAT(expected[0], ::testing::HasSubstr("imu.csv:300"));  // imu.csv first, as read
  for (const DatasetReadingOptions& options : reading_paths()) {
    const DatasetReading reading(dir.str(), options);
    // A wheel.csv read off the caller's thread is still being read: its error is finish()'s.
    if (wheel_path(options) == WheelPath::kCaller) {
      EXPECT_TRUE(reading.failed_so_far()) << describe(options);
    }
    EXPECT_EQ(reading_errors(dir.str(), options), expected) << describe(options);
  }
  // Not a directory, and a directory without dataset.yaml: known before any sensor file.
  std::filesystem::create_directories(dir.file("empty"));
  for (const std::string& where : {dir.file("no-such-dir"), dir.file("empty")}) {
    const DatasetReading reading(where);
    EXPECT_TRUE(reading.failed_so_far()) << where;
    EXPECT_EQ(reading_errors(where, {}), inputs_errors(where)) << where;
  }
}

// wheel.csv parsed in turn with imu.csv on one thread (the 2-core path): the same events, the
// same dataset and the same report as read_dataset_inputs, with the files overlapping in
// time or not, one much longer than the other, wheel.csv broken or absent.
TEST(DatasetReading, WheelInTurnWithImuGivesReadDatasetInputsEventsAndReport) {
  ScratchDir dir, out;
  const DatasetReadingOptions in_turn_every_row{0, 1, 0, kNoCoreCount};
  const DatasetReadingOptions in_turn{0, 64, 0, kNoCoreCount};
  ASSERT_EQ(wheel_path(in_turn), WheelPath::kImuThread);
  struct Layout {
    std::string what;
    int imu_rows;
    int wheel_rows;
    double wheel_start_s;  // the IMU's rows start at 1/3 s
  };
  const std::vector<Layout> layouts{
      {"overlapping, 100 Hz each", 3000, 3000, 0.337},
      {"wheel.csv ten times longer", 300, 3000, 0.0},
      {"imu.csv ten times longer", 3000, 300, 5.0},
      {"wheel.csv after the last IMU row", 500, 500, 100.0},
  };
  int n = 0;
  for (const Layout& layout : layouts) {
    Dataset original = example_dataset();
    original.imu = imu_rows(layout.imu_rows);
    original.wheel.clear();
    for (int i = 0; i < layout.wheel_rows; ++i)
      original.wheel.push_back({layout.wheel_start_s + 0.01 * i, 10.0 + std::sin(0.1 * i)});
    write_dataset(original, dir.str());
    const Dataset inputs = read_dataset_inputs(dir.str());
    const std::vector<Seen> expected = seen_of(EventStream(inputs));
    const std::vector<std::string> expected_files = files_of(inputs, out, "inputs");
    for (const DatasetReadingOptions& options : {in_turn_every_row, in_turn}) {
      DatasetReading reading(dir.str(), options);
      EXPECT_EQ(seen_of(reading.events()), expected) << layout.what << ", " << describe(options);
      const Dataset& read = reading.finish();
      EXPECT_EQ(files_of(read, out, "read" + std::to_string(n++)), expected_files)
          << layout.what << ", " << describe(options);
    }
  }
  // Broken: a bad number, a time step back, a short last row without its newline, both files
  // broken; then wheel.csv absent (a warning; the IMU alone on the thread).
  const std::string wheel_file = dir.file("wheel.csv");
  const std::string imu_file = dir.file("imu.csv");
  Dataset original = example_dataset();
  original.imu = imu_rows(2000);
  original.wheel.clear();
  for (int i = 0; i < 2000; ++i) original.wheel.push_back({0.34 + 0.01 * i, 10.0});
  write_dataset(original, dir.str());
  const std::string clean_wheel = test::read_text(wheel_file);
  const std::string clean_imu = test::read_text(imu_file);
  const auto expect_same_report = [&](const std::string& what) {
    const std::vector<std::string> expected = inputs_errors(dir.str());
    for (const DatasetReadingOptions& options : {in_turn_every_row, in_turn}) {
      EXPECT_EQ(reading_errors(dir.str(), options), expected) << what << ", " << describe(options);
      EXPECT_EQ(reading_errors(dir.str(), options, /*consume=*/false), expected)
          << what << ", not consumed, " << describe(options);
    }
    return expected.size();
  };
  test::replace_line(wheel_file, 1000, "9.99,fast");
  EXPECT_EQ(expect_same_report("a bad wheel speed"), 1U);
  test::write_text(wheel_file, clean_wheel);
  test::replace_line(wheel_file, 1500, "0.5,10");
  EXPECT_EQ(expect_same_report("a wheel time step back"), 1U);
  test::write_text(wheel_file, clean_wheel.substr(0, clean_wheel.size() - 3));
  EXPECT_EQ(expect_same_report("wheel.csv truncated"), 1U);
  test::write_text(wheel_file, clean_wheel);
  test::replace_line(wheel_file, 10, "0.4,fast");
  test::replace_line(imu_file, 1900, "1,0,0,9.8,0,0,x");
  EXPECT_EQ(expect_same_report("both files broken"), 2U);
  test::write_text(imu_file, clean_imu);
  std::filesystem::remove(wheel_file);
  EXPECT_EQ(expect_same_report("wheel.csv absent"), 0U);
  const Dataset inputs = read_dataset_inputs(dir.str());
  DatasetReading reading(dir.str(), in_turn);
  EXPECT_EQ(seen_of(reading.events()), seen_of(EventStream(inputs)));
  EXPECT_TRUE(reading.finish().wheel.empty());
}

TEST(DatasetReading, OptionsAreValidated) {
  EXPECT_NO_THROW(DatasetReadingOptions{}.validate());
  EXPECT_THROW((DatasetReadingOptions{0, 0}.validate()), Error);
  ScratchDir dir;
  write_dataset(example_dataset(), dir.str());
  EXPECT_THROW(DatasetReading(dir.str(), DatasetReadingOptions{0, 0}), Error);
}

}  // namespace
}  // namespace tagnav::io
