// The velocity behind T eq. (2)'s displacement on simulated T courses (noise-free): the
// IMU-propagated option (velocity_source imu-propagated) against the ground truth, and its
// limit case (a zero time constant is the track fit itself).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tagnav/estimators/run.hpp"
#include "tagnav/estimators/togashi.hpp"
#include "tagnav/repro/togashi_runs.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro::togashi {
namespace {

using estimators::TogashiEpoch;
using estimators::TogashiEstimator;
using estimators::TogashiOptions;
using estimators::TogashiVelocitySource;

/// Ground-truth centre at t, linear between the truth samples [m].
Eigen::Vector3d truth_position(const std::vector<io::GroundTruthRecord>& truth, double t) {
  std::size_t k = 0;
  while (k + 2 < truth.size() && truth[k + 1].t < t) ++k;
  const io::GroundTruthRecord& a = truth[k];
  const io::GroundTruthRecord& b = truth[k + 1];
  const double u = b.t > a.t ? std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0) : 0.0;
  return a.position + u * (b.position - a.position);
}

std::vector<TogashiEpoch> run_epochs(const io::Dataset& dataset, const TogashiOptions& options) {
  estimators::DatasetContext context(dataset, nullptr);
  TogashiEstimator estimator(context.context(), options);
  (void)estimators::run_estimator(estimator, dataset, context.road());
  return estimator.epochs();
}

// The simulated T courses are flat, so the flat level frame (imu.tilt_from_accelerometer
// false) is exact there and the test sees the velocity alone, not the accelerating start's
// tilt (docs/reproduction/togashi.md, Fig. 6). Measured (seeds 1-3, backstreet 2 m): mean
// window-displacement error 2.83 / 2.28 / 1.58 m, largest 3.20 m, against 12-24 m travelled in
// the 3 s window; the error is the first track fit's (bootstrap fixes), which the IMU carries.
constexpr double kWindowDisplacementMeanBoundM = 3.5;
constexpr double kWindowDisplacementMaxBoundM = 4.0;

TEST(TogashiVelocity, ImuPropagatedDisplacementOverTheWindowFollowsTheTruth) {
  // GIVEN the noise-free backstreet at 2 m spacing (exact IMU), 8 antennas
  const sim::Scenario scenario = drive_scenario({Course::kBack, 2.0, true});
  TogashiOptions options;
  options.velocity_source = TogashiVelocitySource::kImuPropagated;
  options.imu.tilt_from_accelerometer = false;
  options.reception_window_s = 3.0;  // the window the bounds were measured over (default 1 s)
  for (const std::uint64_t seed : {1u, 2u}) {
    const io::Dataset dataset = sim::simulate(scenario, seed);
    // WHEN the estimator runs with the IMU-propagated velocity
    const std::vector<TogashiEpoch> epochs = run_epochs(dataset, options);
    // THEN every tracked epoch has eq. (2)'s displacement over the whole 3 s window, and it is
    // within the bound of the truth's displacement over the same interval
    double sum = 0.0;
    int count = 0;
    for (const TogashiEpoch& epoch : epochs) {
      if (epoch.bootstrap) {
        EXPECT_FALSE(epoch.has_window_displacement) << epoch.t;
        continue;
      }
      if (epoch.t < options.reception_window_s) continue;
      ASSERT_TRUE(epoch.has_window_displacement) << "seed " << seed << " t " << epoch.t;
      const Eigen::Vector3d truth =
          truth_position(dataset.groundtruth, epoch.t) -
          truth_position(dataset.groundtruth, epoch.t - options.reception_window_s);
      const double error = (epoch.window_displacement_enu - truth).head<2>().norm();
      EXPECT_LT(error, kWindowDisplacementMaxBoundM) << "seed " << seed << " t " << epoch.t;
      sum += error;
      ++count;
    }
    ASSERT_GT(count, 4) << "seed " << seed;
    EXPECT_LT(sum / count, kWindowDisplacementMeanBoundM) << "seed " << seed;
  }
}

// A blend gain of 1 at every epoch replaces the carried velocity by the track's: the option
// then reproduces the track fit's velocity up to rounding.
constexpr double kSameVelocityToleranceM = 1e-9;

TEST(TogashiVelocity, ZeroTimeConstantIsTheTrackFit) {
  const sim::Scenario scenario = drive_scenario({Course::kMain, 2.0, true});
  const io::Dataset dataset = sim::simulate(scenario, 1);
  TogashiOptions track;
  track.velocity_source = TogashiVelocitySource::kTrack;
  TogashiOptions propagated;
  propagated.velocity_source = TogashiVelocitySource::kImuPropagated;
  propagated.velocity_time_constant_s = 1e-9;  // gain 1 - exp(-1e9) = 1
  const std::vector<TogashiEpoch> a = run_epochs(dataset, track);
  const std::vector<TogashiEpoch> b = run_epochs(dataset, propagated);
  ASSERT_EQ(a.size(), b.size());
  int compared = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].has_window_displacement, b[k].has_window_displacement) << a[k].t;
    if (!a[k].has_window_displacement) continue;
    EXPECT_NEAR((a[k].window_displacement_enu - b[k].window_displacement_enu).norm(), 0.0,
                kSameVelocityToleranceM)
        << a[k].t;
    ++compared;
  }
  EXPECT_GT(compared, 3);
}

}  // namespace
}  // namespace tagnav::repro::togashi
