// The building blocks of `reproduce togashi`: antenna subsets, the received-signal count, and
// the `togashi` method end to end on simulated T courses (noise-free and with the profile).
#include "tagnav/repro/togashi_runs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/repro/parallel.hpp"
#include "tagnav/repro/presets.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro::togashi {
namespace {

constexpr RunConfig kEight{8, 0.0};
constexpr RunConfig kFour{4, 0.0};

double mean(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

TEST(TogashiRuns, PresetNamesFollowMakePresets) {
  EXPECT_EQ(preset_name({Course::kBack, 0.25}), "togashi_back_0p25");
  EXPECT_EQ(preset_name({Course::kMain, 1.0}), "togashi_main_1");
  EXPECT_EQ(preset_name({Course::kMain, 20.0}), "togashi_main_20");
  // Every spacing of T Table IV exists on both courses with T's 8 antennas.
  for (const Course course : {Course::kMain, Course::kBack}) {
    for (const double spacing : {0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0}) {
      const sim::Scenario scenario = drive_scenario({course, spacing});
      EXPECT_EQ(scenario.vehicle.antennas.size(), 8u) << preset_name({course, spacing});
    }
  }
}

TEST(TogashiRuns, KeepAntennasRenumbersReadingsAndLeverArms) {
  io::Dataset dataset;
  dataset.meta.antennas = {{1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {-1, 1, 0}, {1, 0, 0}};
  dataset.rfid = {{0.1, 0, 7, -80.0}, {0.1, 4, 7, -81.0}, {0.2, 2, 8, -82.0}, {0.3, 3, 9, -83.0}};
  const io::Dataset kept = keep_antennas(dataset, {2, 0});
  ASSERT_EQ(kept.meta.antennas.size(), 2u);
  EXPECT_EQ(kept.meta.antennas[0], dataset.meta.antennas[2]);
  EXPECT_EQ(kept.meta.antennas[1], dataset.meta.antennas[0]);
  ASSERT_EQ(kept.rfid.size(), 2u);
  EXPECT_EQ(kept.rfid[0].antenna, 1);  // antenna 0 -> index 1
  EXPECT_EQ(kept.rfid[0].tag_id, 7u);
  EXPECT_EQ(kept.rfid[1].antenna, 0);  // antenna 2 -> index 0
  EXPECT_DOUBLE_EQ(kept.rfid[1].rssi, -82.0);
  EXPECT_THROW((void)keep_antennas(dataset, {0, 0}), Error);
  EXPECT_THROW((void)keep_antennas(dataset, {5}), Error);
}

TEST(TogashiRuns, PacketCountIsDistinctTransmissionsInTheInterval) {
  io::Dataset dataset;
  dataset.meta.antennas = {{1, 1, 0}, {1, -1, 0}};
  // One packet of tag 1 heard by both antennas at 0.5 s, tag 2 at 0.9 s and 1.0 s (two
  // packets), tag 1 again at 1.2 s (outside (0, 1]).
  dataset.rfid = {
      {0.5, 0, 1, -80}, {0.5, 1, 1, -81}, {0.9, 0, 2, -80}, {1.0, 1, 2, -80}, {1.2, 0, 1, -80}};
  EXPECT_EQ(packets_in_interval(dataset, 1.0, 1.0), 3);
  EXPECT_EQ(packets_in_interval(dataset, 2.0, 1.0), 1);  // (1, 2]: 1.0 excluded, 1.2 kept
  EXPECT_EQ(packets_in_interval(dataset, 1.5, 1.0), 3);  // (0.5, 1.5]: 0.9, 1.0, 1.2
  EXPECT_EQ(packets_in_interval(dataset, 0.4, 1.0), 0);
}

// Noise-free, T's method is not exact, and on T's short courses far from lane level:
// - every eq. (3) point is the foot of the perpendicular from the antenna onto a line through
//   two tags; eq. (4) favours pairs of close tags, which lie on the same road edge, so an
//   antenna is pulled towards its tag row (decimetres; docs/methods/togashi.md, Findings);
// - eq. (2) needs the velocity, which comes from a track of >= 3 fixes: the first epochs of a
//   7-10 s drive are bootstrap fixes (uncompensated, lagging by ~speed x 0.5 s), and the track
//   fitted on metre-level fixes gives a velocity whose heading errs by 10-25 deg, which moves
//   3 s old receptions sideways by metres; the preset's accelerating start also tilts the IMU
//   level frame by a/g (imu.tilt_from_accelerometer).
// Measured on this drive (release build, 2026-12-14, defaults with bootstrap_extrapolation
// and the 1 s reception window): mean 2.31 / 2.32 m for seeds 1 / 2, mean |lateral|
// 1.77 / 1.23 m (before: 3.45 / 3.77 m and 2.14 / 1.44 m; with the extrapolation but the 3 s
// window 3.10 / 3.23 m and 2.29 / 1.42 m). The bounds pin that level plus a margin small
// enough that either earlier state fails them (a regression, not the SPEC's lane level,
// which this implementation does not reach on T's courses; reported).
constexpr double kRegressionMarginM = 0.25;
constexpr double kNoiseFreeMeanBoundM = 2.32 + kRegressionMarginM;
constexpr double kNoiseFreeLateralBoundM = 1.77 + kRegressionMarginM;

TEST(TogashiRuns, NoiseFreeBackstreetHasAFixEveryEpochAndTheMethodsFloor) {
  // GIVEN the backstreet at 2 m spacing without any noise, T's 8 antennas
  const sim::Scenario scenario = drive_scenario({Course::kBack, 2.0, true});
  EXPECT_EQ(scenario.channel.shadowing_sigma_db, 0.0);
  EXPECT_EQ(scenario.channel.air_time_s, 0.0);
  for (const std::uint64_t seed : {1u, 2u}) {
    // WHEN the drive is simulated and the estimator runs with its defaults
    const DriveResult result = run_scenario(scenario, seed, {kEight});
    const RunResult& run = result.runs.front();
    // THEN every epoch has a fix, and the error stays at the measured floor
    ASSERT_GT(run.scored, 5u) << "seed " << seed;
    EXPECT_EQ(run.fixes, run.epochs) << "seed " << seed;
    EXPECT_LT(run.mean_error_m, kNoiseFreeMeanBoundM) << "seed " << seed;
    EXPECT_LT(run.lateral_abs_m, kNoiseFreeLateralBoundM) << "seed " << seed;
    for (const EpochResult& epoch : run.timeline) {
      EXPECT_TRUE(epoch.fix) << epoch.t;
      EXPECT_TRUE(std::isfinite(epoch.error_m)) << epoch.t;
    }
  }
}

TEST(SlowTogashiRuns, UnderNoiseErrorFallsAsTagsGetDenser) {
  // GIVEN the backstreet with the togashi profile's noise at 1 m and 10 m spacing, 3 seeds
  std::vector<double> dense;
  std::vector<double> sparse;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    dense.push_back(run_drive({Course::kBack, 1.0}, seed, {kEight}).runs[0].mean_error_m);
    sparse.push_back(run_drive({Course::kBack, 10.0}, seed, {kEight}).runs[0].mean_error_m);
  }
  // THEN the mean error over seeds is lower with denser tags (T Fig. 6). Measured (release):
  // 3.80 m at 1 m vs 6.70 m at 10 m.
  EXPECT_LT(mean(dense), mean(sparse));
}

TEST(TogashiRuns, FourAntennaRunKeepsTheCornerAntennasOfTheSameDrive) {
  // GIVEN one noisy drive at 5 m spacing (few signals: fast)
  const DriveResult result = run_drive({Course::kBack, 5.0}, 1, {kEight, kFour});
  ASSERT_EQ(result.runs.size(), 2u);
  const RunResult& eight = result.runs[0];
  const RunResult& four = result.runs[1];
  // THEN both ran the same epochs on the same packets (the receiver is shared)
  ASSERT_EQ(eight.timeline.size(), four.timeline.size());
  for (std::size_t i = 0; i < eight.timeline.size(); ++i) {
    EXPECT_DOUBLE_EQ(eight.timeline[i].t, four.timeline[i].t);
    EXPECT_EQ(eight.timeline[i].packets, four.timeline[i].packets);
  }
  EXPECT_GT(eight.scored, 0u);
  EXPECT_GT(four.scored, 0u);
  EXPECT_GT(result.packets_per_s.size(), 5u);
}

// T Fig. 8: "the maximum number of received signals remains around 33" as spacing shrinks.
// The profile's air time (13 ms) was calibrated on it (docs/reproduction/togashi.md); measured
// per-seed maxima at 0.25 m, seeds 1-5 (release): mean 33.0. "Around 33" read as +-15 %.
constexpr double kFig8Maximum = 33.0;
constexpr double kFig8Tolerance = 0.15;

TEST(TogashiRuns, ProfileSaturatesNearTheFig8Maximum) {
  // GIVEN the backstreet at 0.25 m spacing with the togashi profile, seeds 1-5
  double max_sum = 0.0;
  double median_sum = 0.0;
  const std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5};
  for (const std::uint64_t seed : seeds) {
    const io::Dataset dataset = sim::simulate(drive_scenario({Course::kBack, 0.25}), seed);
    std::vector<int> counts;
    for (double t = 1.0; t <= dataset.imu.back().t; t += 1.0)
      counts.push_back(packets_in_interval(dataset, t, 1.0));
    std::sort(counts.begin(), counts.end());
    max_sum += counts.back();
    median_sum += counts[counts.size() / 2];
  }
  const double n = static_cast<double>(seeds.size());
  // THEN the decoded packets per 1 s estimation peak near T's 33, and the typical count is
  // well below the offered load (640 tags in range / 3 s = 213 packets/s): collisions bound it
  EXPECT_NEAR(max_sum / n, kFig8Maximum, kFig8Tolerance * kFig8Maximum);
  EXPECT_LT(median_sum / n, kFig8Maximum);
}

TEST(TogashiRuns, ParallelDrivesGiveTheSameResultsAsSequentialOnes) {
  // GIVEN four drives (two courses x two seeds) at 5 m spacing (few signals: fast)
  const std::vector<std::pair<Drive, std::uint64_t>> jobs{{{Course::kBack, 5.0}, 1},
                                                          {{Course::kMain, 5.0}, 1},
                                                          {{Course::kBack, 5.0}, 2},
                                                          {{Course::kMain, 5.0}, 2}};
  const auto run_all = [&](unsigned threads) {
    std::vector<DriveResult> results(jobs.size());
    parallel_for(jobs.size(), threads, [&](std::size_t i) {
      results[i] = run_drive(jobs[i].first, jobs[i].second, {kEight, kFour});
    });
    return results;
  };
  // WHEN they run one after the other and on two threads at once
  const std::vector<DriveResult> sequential = run_all(1);
  const std::vector<DriveResult> parallel = run_all(2);
  // THEN every epoch is bit-identical: no shared mutable state in sim, estimators or eval
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    EXPECT_EQ(sequential[i].packets_per_s, parallel[i].packets_per_s);
    for (std::size_t c = 0; c < 2; ++c) {
      const RunResult& a = sequential[i].runs[c];
      const RunResult& b = parallel[i].runs[c];
      ASSERT_EQ(a.timeline.size(), b.timeline.size());
      for (std::size_t k = 0; k < a.timeline.size(); ++k) {
        EXPECT_EQ(a.timeline[k].fix, b.timeline[k].fix);
        EXPECT_EQ(a.timeline[k].error_m, b.timeline[k].error_m) << "job " << i << " epoch " << k;
      }
    }
  }
}

}  // namespace
}  // namespace tagnav::repro::togashi
