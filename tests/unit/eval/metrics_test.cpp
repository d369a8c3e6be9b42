// Metrics (SPEC §5.1) on hand-made cases with hand-computed answers.
#include "tagnav/eval/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tagnav/core/error.hpp"
#include "tagnav/geo/road.hpp"

namespace tagnav::eval {
namespace {

using estimators::Estimate;

constexpr double kTol = 1e-12;  // a few operations on numbers of order 10

// Truth: 1 m/s east along y = 1.75 (centre of lane 1 of a 2 x 3.5 m road on the x axis).
std::vector<io::GroundTruthRecord> straight_truth() {
  std::vector<io::GroundTruthRecord> truth;
  for (int k = 0; k <= 100; ++k) {
    io::GroundTruthRecord record;
    record.t = k * 0.1;
    record.position = Eigen::Vector3d(record.t, 1.75, 0.0);
    record.yaw = 0.0;
    record.speed = 1.0;
    record.lane = 1;
    truth.push_back(record);
  }
  return truth;
}

geo::Road two_lane_road() {
  geo::RoadSpec spec;
  spec.centreline = {Eigen::Vector3d(-10, 0, 0), Eigen::Vector3d(30, 0, 0)};
  spec.lane_widths_m = {3.5, 3.5};
  return geo::Road(spec);
}

Estimate at(double t, double dx, double dy) {
  Estimate estimate;
  estimate.t = t;
  estimate.position = Eigen::Vector3d(t + dx, 1.75 + dy, 0.0);
  return estimate;
}

// Horizontal errors 0.5, 1, 2, 5, 0 at t = 1..5.
std::vector<Estimate> five_estimates() {
  std::vector<Estimate> estimates = {at(1, 0, 0.5), at(2, 1, 0), at(3, 0, -2), at(4, 3, 4),
                                     at(5, 0, 0)};
  estimates[0].has_velocity = true;
  estimates[0].velocity = Eigen::Vector2d(1.5, 0.0);  // speed error +0.5
  estimates[1].has_yaw = true;
  estimates[1].yaw = -0.1;
  return estimates;
}

TEST(Metrics, StatisticsOfHandMadeErrors) {
  const geo::Road road = two_lane_road();
  const Metrics metrics = evaluate(five_estimates(), straight_truth(), &road);
  EXPECT_EQ(metrics.epochs_scored, 5u);
  EXPECT_NEAR(metrics.horizontal.rms, std::sqrt(30.25 / 5.0), kTol);
  EXPECT_NEAR(metrics.horizontal.mean, 1.7, kTol);
  EXPECT_NEAR(metrics.horizontal.median, 1.0, kTol);
  EXPECT_NEAR(metrics.horizontal.max, 5.0, kTol);
  EXPECT_NEAR(metrics.horizontal.p95, 4.4, kTol);  // sorted 0 .5 1 2 5: 2 + 0.8 * 3
  // Lateral +0.5, 0, -2, +4, 0; along 0, 1, 0, 3, 0.
  EXPECT_NEAR(metrics.lateral_abs.mean, 6.5 / 5.0, 1e-9);
  EXPECT_NEAR(metrics.lateral_bias_m, 2.5 / 5.0, 1e-9);
  EXPECT_NEAR(metrics.along_abs.max, 3.0, 1e-9);
  EXPECT_NEAR(metrics.along_bias_m, 4.0 / 5.0, 1e-9);
  // Lanes from positions: y = 2.25, 1.75 (lane 1), -0.25 (lane 0: wrong), 5.75 (beyond the
  // left edge: map-matched to lane 1), 1.75.
  EXPECT_EQ(metrics.lane_epochs, 5u);
  EXPECT_NEAR(metrics.lane_rate, 0.8, kTol);
  EXPECT_EQ(metrics.speed_abs.count, 1u);
  EXPECT_NEAR(metrics.speed_abs.max, 0.5, kTol);
  EXPECT_EQ(metrics.yaw_abs.count, 1u);
  EXPECT_NEAR(metrics.yaw_abs.max, 0.1, kTol);
  EXPECT_NEAR(metrics.output_rate_hz, 1.0, kTol);
  // Truth spans 10 s at a 1 s output interval: 10 epochs expected, 5 given.
  EXPECT_EQ(metrics.expected_epochs, 10u);
  EXPECT_NEAR(metrics.fix_availability, 0.5, kTol);
  ASSERT_EQ(metrics.cdf.size(), 5u);
  EXPECT_NEAR(metrics.cdf[2].first, 1.0, kTol);
  EXPECT_NEAR(metrics.cdf[2].second, 0.6, kTol);
  EXPECT_NEAR(metrics.cdf.back().second, 1.0, kTol);
}

TEST(Metrics, ExcludeEndsAndWindowSelectEpochs) {
  MetricsOptions ends;
  ends.exclude_ends = true;
  const Metrics without_ends = evaluate(five_estimates(), straight_truth(), nullptr, ends);
  EXPECT_EQ(without_ends.epochs_scored, 3u);  // errors 1, 2, 5
  EXPECT_NEAR(without_ends.horizontal.mean, 8.0 / 3.0, kTol);
  EXPECT_EQ(without_ends.lane_epochs, 0u);  // no road: no lane score
  MetricsOptions window;
  window.window = std::make_pair(2.0, 4.0);
  const Metrics windowed = evaluate(five_estimates(), straight_truth(), nullptr, window);
  EXPECT_EQ(windowed.epochs_scored, 3u);
  EXPECT_NEAR(windowed.horizontal.max, 5.0, kTol);
  EXPECT_EQ(windowed.expected_epochs, 2u);  // a 2 s window at 1 s
  EXPECT_NEAR(windowed.fix_availability, 1.0, kTol);
  window.window = std::make_pair(4.0, 2.0);
  EXPECT_THROW((void)evaluate(five_estimates(), straight_truth(), nullptr, window), Error);
}

TEST(Metrics, TruthIsInterpolatedAndYawWrapsAcrossPi) {
  // Truth every 1 s, turning through +-pi; estimate between samples.
  std::vector<io::GroundTruthRecord> truth(2);
  truth[0].t = 10.0;
  truth[0].position = Eigen::Vector3d(0, 0, 0);
  truth[0].yaw = std::numbers::pi - 0.1;
  truth[0].speed = 2.0;
  truth[1].t = 11.0;
  truth[1].position = Eigen::Vector3d(4, 2, 0);
  truth[1].yaw = -std::numbers::pi + 0.1;
  truth[1].speed = 4.0;
  Estimate estimate;
  estimate.t = 10.25;
  estimate.position = Eigen::Vector3d(1.0, 0.5 + 0.3, 0);  // truth there: (1, 0.5)
  estimate.has_yaw = true;
  estimate.yaw = -std::numbers::pi + 0.01;  // truth there: pi - 0.05, i.e. 0.06 away
  estimate.has_velocity = true;
  estimate.velocity = Eigen::Vector2d(0, 2.5);  // truth speed 2.5
  Estimate late = estimate;
  late.t = 12.0;  // after the truth: not scored
  const Metrics metrics = evaluate({estimate, late}, truth, nullptr);
  ASSERT_EQ(metrics.epochs_scored, 1u);
  EXPECT_EQ(metrics.outside_truth, 1u);
  EXPECT_NEAR(metrics.per_epoch[0].horizontal_m, 0.3, kTol);
  EXPECT_NEAR(metrics.per_epoch[0].yaw_error_rad, 0.06, 1e-12);
  EXPECT_NEAR(metrics.per_epoch[0].speed_error_mps, 0.0, kTol);
}

TEST(Metrics, TruthGapsAndEmptyInputs) {
  std::vector<io::GroundTruthRecord> truth = straight_truth();
  truth.erase(truth.begin() + 20, truth.begin() + 60);  // no truth in (1.9, 6.0)
  const Metrics metrics = evaluate(five_estimates(), truth, nullptr);
  EXPECT_EQ(metrics.epochs_scored, 1u);  // only t = 1
  EXPECT_EQ(metrics.outside_truth, 4u);
  const Metrics empty = evaluate({}, straight_truth(), nullptr);
  EXPECT_EQ(empty.epochs_scored, 0u);
  EXPECT_EQ(empty.horizontal.count, 0u);
  EXPECT_EQ(empty.fix_availability, 0.0);
}

TEST(Metrics, PercentileMatchesLinearInterpolation) {
  EXPECT_NEAR(percentile({3, 1, 2, 4}, 0.5), 2.5, kTol);
  EXPECT_NEAR(percentile({3, 1, 2, 4}, 0.95), 3.85, kTol);
  EXPECT_NEAR(percentile({7}, 0.95), 7.0, kTol);
  const ErrorStats stats = error_stats({1, 1, 1, 1});
  EXPECT_NEAR(stats.rms, 1.0, kTol);
  EXPECT_NEAR(stats.p95, 1.0, kTol);
}

}  // namespace
}  // namespace tagnav::eval
