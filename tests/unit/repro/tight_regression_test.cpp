// Regression figures of `tight` on simulated drives through the benchmark's protocol
// (repro/benchmark.hpp: the preset simulated, its site surveyed, tight's law fitted, no
// initial state): each pins a change to one traced drive, beside the option that undoes it.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "tagnav/repro/benchmark.hpp"

namespace tagnav::repro {
namespace {

// A variant of tight: its label and its options over tight's defaults.
struct Variant {
  std::string label;
  std::string options;
};

// One preset, tight (with `own` over its defaults) and its variants, one seed (one simulated
// drive for all); the bound is not needed here. Every run is tight's and without error, in
// that order: `runs` holds tight's, then each variant's.
void tight_runs(const std::string& preset, std::uint64_t seed, const std::string& own,
                const std::vector<Variant>& variants, std::vector<BenchmarkRun>& runs) {
  BenchmarkOptions options;
  options.presets = {preset};
  options.methods = {"tight"};
  options.seeds = {seed};
  options.threads = 1;
  options.bound = false;
  if (!own.empty()) options.method_configs.push_back({"tight", "own.yaml", own, ""});
  for (const Variant& v : variants) {
    options.method_configs.push_back({"tight", v.label + ".yaml", v.options, v.label});
  }
  const BenchmarkResult result = run_benchmark(options);
  ASSERT_EQ(result.runs.size(), variants.size() + 1);
  ASSERT_EQ(result.runs.front().method, "tight");
  for (const BenchmarkRun& run : result.runs) ASSERT_TRUE(run.error.empty()) << run.method;
  runs = result.runs;
}

// tight_runs with one variant.
void tight_beside(const std::string& preset, std::uint64_t seed, const std::string& own,
                  const std::string& label, const std::string& variant, BenchmarkRun& own_run,
                  BenchmarkRun& variant_run) {
  std::vector<BenchmarkRun> runs;
  ASSERT_NO_FATAL_FAILURE(tight_runs(preset, seed, own, {{label, variant}}, runs));
  own_run = runs[0];
  variant_run = runs[1];
}

// The heading as committed until session 18: the winner's, q_yaw 1e-5 throughout.
const std::string kHeadingAsCommitted =
    "start: {reopen_heading_sigma_rad: 0, committed_q_yaw_rad2ps: 0}";

TEST(TightRegression, AReSearchKeepsTheHeldFilterUntilItIsBeaten) {
  // GIVEN the demo drive with 5 % of its readings +20 dB (seed 101: the lock monitor trips
  // on the outliers every few seconds) WHEN a re-search's winner must lead the held filter by
  // the commit margin (lock.held_until_beaten, the default since session 16) THEN the drive
  // is decimetre-level (0.14 m measured); WHEN any lead wins (sessions 13–15) THEN a winner
  // 0.3 nats ahead of the held filter at 9.5 s, 0.5 m off, is committed with its wheel scale
  // reopened, and the next re-search commits 2.4 m ahead (0.59 m measured).
  // Both without the learnt outlier share (the default too since session 16), which takes
  // most of those re-searches away, and with the heading as committed until session 18 (its
  // reopened heading brings the any-lead run back too: 0.15 m).
  BenchmarkRun held;
  BenchmarkRun any_lead;
  ASSERT_NO_FATAL_FAILURE(tight_beside(
      "default_outliers_5pct_20db", 101,
      "{lock: {learn_outlier_share: false}, " + kHeadingAsCommitted + "}", "any-lead",
      "{lock: {learn_outlier_share: false, held_until_beaten: false}, " + kHeadingAsCommitted + "}",
      held, any_lead));
  EXPECT_LT(held.rms_m, 0.2);
  EXPECT_GT(any_lead.rms_m, 0.4);
  EXPECT_GT(held.availability, 0.7);
}

TEST(TightRegression, TheLockMonitorLearnsTheChannelsOutlierShare) {
  // GIVEN the same drive (5 % of the readings +20 dB: ~9 gated rows in every 2 s window of
  // ~180, against 3 to trip) WHEN a re-search that keeps the held filter teaches the monitor
  // the share its burst had gated (lock.learn_outlier_share, the default since session 16)
  // THEN the re-searches stop after the first false alarms: availability 0.98 and 0.06 m
  // measured; WHEN the count alone decides THEN it re-searches every ~2.6 s without output:
  // availability 0.78, 0.14 m.
  BenchmarkRun learnt;
  BenchmarkRun counted;
  ASSERT_NO_FATAL_FAILURE(tight_beside("default_outliers_5pct_20db", 101, "", "count",
                                       "lock: {learn_outlier_share: false}", learnt, counted));
  EXPECT_GT(learnt.availability, 0.9);
  EXPECT_LT(counted.availability, 0.85);
  EXPECT_LT(learnt.rms_m, 0.1);
  EXPECT_GT(counted.rms_m, 0.1);
}

TEST(TightRegression, SigmaPointsKeepASparseTunnelsReadingsFromLookingLikeOutliers) {
  // GIVEN the 1 km tunnel of S's hardware (one roof reader, tags every 6 m on each wall,
  // ~4 readings a second; seed 112, whose wheel reads +5.1 %) WHEN the committed filter's
  // rows are predicted by sigma points while its position σ exceeds 0.15 m
  // (linearisation.sigma_points, the default since session 17) THEN it holds the track:
  // 0.94 m measured, availability 0.94; WHEN first order (sessions 5–16) THEN the commit's
  // along-track error grows with the wheel scale on the law's flat part (3–8 m, where the
  // readings nearer the tag look like outliers), the lock is lost at 24 s and a second
  // start settles 2.3 m ahead: 3.90 m, availability 0.82. Both without the fringe scan (the
  // default since session 18), which also brings the first-order filter back on this drive.
  BenchmarkRun sigma_points;
  BenchmarkRun first_order;
  ASSERT_NO_FATAL_FAILURE(
      tight_beside("tunnel_straight_1km", 112, "lock: {scan_along_m: 0}", "first-order",
                   "{lock: {scan_along_m: 0}, linearisation: {sigma_points: false}}", sigma_points,
                   first_order));
  EXPECT_LT(sigma_points.rms_m, 1.5);
  EXPECT_GT(first_order.rms_m, 2.5);
  EXPECT_GT(sigma_points.availability, first_order.availability);
}

TEST(TightRegression, TheFringesVarianceKeepsASharpChannelsSearchOnTheTruth) {
  // GIVEN the demo drive without noise (exact readings, rssi_sigma at its 1 dB floor; seed 3)
  // WHEN the search's rows carry the fringes' variance over each hypothesis' cell
  // (start.fringe_variance, opt-in since session 18) THEN the hypothesis nearest the truth
  // wins and the drive is millimetre-level (0.005 m measured); WHEN they do not (the default)
  // THEN the search commits at 0.8 s 2.2 m across the road (0.4 m past the lane line) with σ
  // 0.017 m — a hypothesis on a fringe that the averaged law's mean happened to fit within
  // 1 dB — until the lock monitor re-searches at 2.7 s (0.40 m measured).
  BenchmarkRun fringes;
  BenchmarkRun plain;
  ASSERT_NO_FATAL_FAILURE(tight_beside("default_noise_free", 3, "start: {fringe_variance: true}",
                                       "plain", "start: {fringe_variance: false}", fringes, plain));
  EXPECT_LT(fringes.rms_m, 0.02);
  EXPECT_GT(plain.rms_m, 0.2);
}

TEST(TightRegression, TheFringeScanBringsAFilterATagPassOffBackWithItsSpeed) {
  // GIVEN S's comprehensive tunnel (one roof reader, tags every 6 m on each wall, 2.2 m/s;
  // seed 2: the start commits 1.5 m ahead with the wheel's +4 % scale reopened at 0, and the
  // drive's shadowing pushes the scale the wrong way) WHEN the fringe scan runs (the default
  // since session 18: ±8 m over 10 s while the position σ exceeds 0.15 m, the move carrying
  // the speed and scale by their regression on the position) THEN the track is regained at
  // 28 s and held: 1.97 m measured; WHEN the scan moves the position alone THEN the speed
  // that drove the filter off drives it off again (2.55 m); WHEN there is no scan THEN the
  // error grows to 8 m by 52 s, where the lock is lost: 5.29 m.
  std::vector<BenchmarkRun> runs;
  ASSERT_NO_FATAL_FAILURE(tight_runs(
      "song_comprehensive_walls", 2, "",
      {{"no-scan", "lock: {scan_along_m: 0}"}, {"position-only", "lock: {scan_regress: false}"}},
      runs));
  const BenchmarkRun& scanned = runs[0];
  const BenchmarkRun& unscanned = runs[1];
  const BenchmarkRun& position_only = runs[2];
  EXPECT_LT(scanned.rms_m, 2.5);
  EXPECT_GT(unscanned.rms_m, 4.0);
  EXPECT_GT(scanned.availability, unscanned.availability);
  EXPECT_LT(scanned.rms_m, position_only.rms_m);
}

TEST(TightRegression, AGyroGradeHeadingCrossesAnRfidOutage) {
  // GIVEN the demo drive with a 10 s RFID outage (seed 2: dead reckoning from 30 to 40 s, the
  // lateral error grows with the heading's) WHEN the search's commit reopens the heading and
  // the gyro bias and the committed filter's heading model error is 1e-6 rad²/s (the defaults
  // since session 18) THEN the outage costs little: 0.086 m measured (the clean drive 0.06);
  // WHEN the winner's heading is kept and q_yaw stays 1e-5 (sessions 5–17) THEN the heading
  // the rows had held loosely drifts 0.37 m across in the outage: 0.127 m.
  BenchmarkRun gyro_grade;
  BenchmarkRun as_committed;
  ASSERT_NO_FATAL_FAILURE(tight_beside("default_rfid_outage_10s", 2, "", "as-committed",
                                       kHeadingAsCommitted, gyro_grade, as_committed));
  EXPECT_LT(gyro_grade.rms_m, 0.1);
  EXPECT_GT(as_committed.rms_m, 0.11);
}

TEST(TightRegression, AGrowingLeadIsNotThrownAwayAtTheRestart) {
  // GIVEN S's straight tunnel (one roof reader; seed 1: 102 readings in 27 s) WHEN a search
  // whose leader leads by start.extend_lead (5, the default since session 19) is not
  // restarted at max_wait_s for up to extend_s more THEN the first search, 9.4 nats ahead when its
  // restart falls due at 7.5 s (the leader 0.5 m from the car), reaches the commit margin at
  // 8.5 s: 0.68 m measured; WHEN every search restarts at max_wait_s (sessions 5–18) THEN
  // four searches, none reaching the margin of 10, and no fix on the whole drive.
  BenchmarkRun extended;
  BenchmarkRun restarted;
  ASSERT_NO_FATAL_FAILURE(tight_beside("song_straight_walls", 1, "", "restarted",
                                       "start: {extend_lead: 0}", extended, restarted));
  EXPECT_GT(extended.scored, 0U);
  EXPECT_LT(extended.rms_m, 1.0);
  EXPECT_EQ(restarted.scored, 0U);
  EXPECT_EQ(restarted.estimates, 0U);
}

TEST(TightRegression, ALaneChangeAtWalkingPaceIsFollowed) {
  // GIVEN S's lane-change drive (one roof reader, 2.2 m/s; seed 101: the car moves 3 m across
  // from 17.5 to 22.5 s, its heading up to 0.4 rad off the road's) WHEN the committed filter's
  // heading prior is left out while the gyro turns the car against the road
  // (road_constraint.heading_release_radps, the default since session 19) THEN the lane change
  // is followed: 1.61 m measured, availability 0.85; WHEN the prior stays (sessions 5–18)
  // THEN ten prior rows a second hold the heading to the road's, the filter moves 1.2 m
  // across, and the along-track error grows to 10 m: 6.16 m, availability 0.68.
  BenchmarkRun released;
  BenchmarkRun pinned;
  ASSERT_NO_FATAL_FAILURE(tight_beside("song_pattern6_lane_change_straight", 101, "", "pinned",
                                       "road_constraint: {heading_release_radps: 0}", released,
                                       pinned));
  EXPECT_LT(released.rms_m, 2.5);
  EXPECT_GT(pinned.rms_m, 4.0);
  EXPECT_GT(released.availability, pinned.availability);
}

}  // namespace
}  // namespace tagnav::repro
