// run_estimator over io::DatasetReading::events() (`tagnav locate`: the estimator runs while
// imu.csv is still being parsed, docs/performance.md "Session 11") gives the run over the
// complete dataset, estimate for estimate and bit for bit, whichever way the IMU rows arrive.

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <unistd.h>

#include "song_test_drive.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_reading.hpp"

namespace tagnav::estimators {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_estimates(const std::vector<Estimate>& a, const std::vector<Estimate>& b,
                           const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Estimate& x = a[i];
    const Estimate& y = b[i];
    bool same = same_bits(x.t, y.t) && x.has_velocity == y.has_velocity && x.has_yaw == y.has_yaw &&
                same_bits(x.yaw, y.yaw) && x.has_covariance == y.has_covariance &&
                x.lane == y.lane && same_bits(x.lane_prob, y.lane_prob) &&
                x.signals_used == y.signals_used;
    for (int k = 0; k < 3; ++k) same = same && same_bits(x.position[k], y.position[k]);
    for (int k = 0; k < 2; ++k) same = same && same_bits(x.velocity[k], y.velocity[k]);
    for (int k = 0; k < 4; ++k) same = same && same_bits(x.covariance(k), y.covariance(k));
    ASSERT_TRUE(same) << what << ": estimate " << i << " at t = " << x.t << " differs";
  }
}

TEST(RunOverReading, EstimatesEqualTheRunOverTheCompleteDataset) {
  testing::DriveOptions options;
  options.duration_s = 20.0;  // 2 000 IMU rows: enough rows to publish one at a time
  const testing::Drive drive = testing::make_drive(options);
  io::Dataset written;
  written.meta = drive.meta;
  written.meta.imu.present = written.meta.wheel.present = written.meta.compass.present =
      written.meta.rfid.present = true;
  written.tags = drive.tags;
  for (const io::Event& event : drive.events) {
    std::visit(
        [&](const auto& record) {
          using R = std::decay_t<decltype(record)>;
          if constexpr (std::is_same_v<R, io::ImuRecord>) written.imu.push_back(record);
          if constexpr (std::is_same_v<R, io::WheelRecord>) written.wheel.push_back(record);
          if constexpr (std::is_same_v<R, io::CompassRecord>) written.compass.push_back(record);
          if constexpr (std::is_same_v<R, io::RfidRecord>) written.rfid.push_back(record);
        },
        event);
  }
  ASSERT_GE(written.imu.size(), 2000U);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("tagnav_run_over_reading_" + std::to_string(::getpid()));
  io::write_dataset(written, dir.string());
  const io::Dataset complete = io::read_dataset_inputs(dir.string());
  const YAML::Node config(YAML::NodeType::Map);
  for (const std::string method : {"fusion-ekf", "ukf", "fukf", "dr", "multilateration"}) {
    const DatasetContext context(complete, nullptr);
    const RunResult expected = run_method(method, config, complete, context);
    // Every method estimates along the drive (multilateration once a second, the filters at
    // 10 Hz): the comparison below is over real output.
    ASSERT_GE(expected.estimates.size(), 15U) << method;
    // On the caller's thread (the default for a small file), on the second thread publishing
    // every row (the most hand-overs; io's tests cover other paces), with wheel.csv on a
    // third thread too, and with wheel.csv in turn with imu.csv on the second (no machine has
    // the cores asked for).
    constexpr unsigned kNoCoreCount = std::numeric_limits<unsigned>::max();
    for (const io::DatasetReadingOptions& reading_options :
         {io::DatasetReadingOptions{}, io::DatasetReadingOptions{0, 1},
          io::DatasetReadingOptions{0, 1, 0, 0},
          io::DatasetReadingOptions{0, 1, 0, kNoCoreCount}}) {
      const std::string what =
          method + ", published every " + std::to_string(reading_options.publish_rows) +
          " rows, wheel " +
          (reading_options.wheel_thread_min_bytes > 0               ? "on the caller's thread"
           : reading_options.wheel_thread_min_cores == kNoCoreCount ? "in turn with the IMU"
                                                                    : "on its own thread");
      io::DatasetReading reading(dir.string(), reading_options);
      const DatasetContext reading_context(reading.dataset(), nullptr);
      const auto estimator = make_estimator(method, reading_context.context(), config);
      const RunResult run = run_estimator(*estimator, reading.events(), reading_context.road(), {});
      (void)reading.finish();
      expect_same_estimates(run.estimates, expected.estimates, what);
      EXPECT_EQ(run.events_total, expected.events_total) << what;
      EXPECT_EQ(run.summary.events_used, expected.summary.events_used) << what;
      EXPECT_EQ(run.summary.ignored, expected.summary.ignored) << what;
      EXPECT_EQ(run.summary.rejected, expected.summary.rejected) << what;
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tagnav::estimators
