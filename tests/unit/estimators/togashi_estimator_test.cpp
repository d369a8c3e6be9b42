// The `togashi` streaming estimator (T Tab. I) on small analytic drives, and its handling of
// bad input (no signals, one signal, silent antennas, missing IMU, unknown tags, bad YAML).
#include "tagnav/estimators/togashi.hpp"

#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators {
namespace {

constexpr double kGravity = 9.80665;
constexpr double kR1Dbm = -70.0;  // T Tab. V

std::vector<Eigen::Vector3d> eight_antennas() {
  // T Tab. IV: corners and mid-sides of a 3.5 m x 1.5 m car; 1 m above the road.
  return {{1.75, 0.75, 1.0}, {1.75, -0.75, 1.0}, {-1.75, 0.75, 1.0}, {-1.75, -0.75, 1.0},
          {0.0, 0.75, 1.0},  {0.0, -0.75, 1.0},  {1.75, 0.0, 1.0},   {-1.75, 0.0, 1.0}};
}

/// A straight drive along +x at constant speed (yaw 0) past tags on both road edges,
/// noise-free: exact free-space RSSI (T eq. (1) inverted), exact IMU, no collisions.
struct StraightDrive {
  double spacing_m = 1.0;
  double half_width_m = 1.75;  // backstreet: 3.5 m wide (T Tab. II)
  double speed_mps = 8.0;
  double lateral_m = 0.0;  // car centre's offset from the road centre
  double duration_s = 10.0;
  double tx_interval_s = 3.0;           // T Tab. IV
  double range_m = 20.0;                // T Tab. IV has 40 m; 20 m keeps the test fast
  double reception_probability = 0.35;  // stands in for collisions: ~30 signals per antenna
  std::vector<Eigen::Vector3d> antennas = eight_antennas();
  unsigned seed = 1;

  io::DatasetMeta meta;
  site::TagDatabase tags;
  std::vector<io::Event> events;

  [[nodiscard]] Eigen::Vector3d centre(double t) const { return {speed_mps * t, lateral_m, 0.0}; }

  void build() {
    meta.antennas = antennas;
    std::vector<site::Tag> tag_list;
    io::TagId id = 1;
    for (double x = -60.0; x <= speed_mps * duration_s + 60.0; x += spacing_m) {
      for (const double y : {-half_width_m, half_width_m}) {
        site::Tag tag;
        tag.id = id++;
        tag.position_enu = Eigen::Vector3d(x, y, 0.0);
        tag_list.push_back(tag);
      }
    }
    tags = site::TagDatabase(tag_list);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> phase(0.0, tx_interval_s);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<std::pair<double, io::Event>> timed;
    for (const site::Tag& tag : tags.tags()) {
      for (double t = phase(rng); t < duration_s; t += tx_interval_s) {
        for (std::size_t a = 0; a < antennas.size(); ++a) {
          const double d = (centre(t) + antennas[a] - tag.position_enu).norm();
          if (d > range_m || unit(rng) > reception_probability) continue;
          const double rssi = kR1Dbm - 20.0 * std::log10(d);
          timed.emplace_back(t, io::RfidRecord{t, static_cast<int>(a), tag.id, rssi});
        }
      }
    }
    for (int k = 0; k <= static_cast<int>(duration_s * 30.0); ++k) {
      const double t = k / 30.0;
      timed.emplace_back(t, io::ImuRecord{t, {0, 0, kGravity}, {0, 0, 0}});
    }
    std::stable_sort(timed.begin(), timed.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [t, event] : timed) events.push_back(event);
  }

  [[nodiscard]] EstimatorContext context() const {
    EstimatorContext context;
    context.meta = &meta;
    context.tags = &tags;
    return context;
  }
};

std::vector<Estimate> run(TogashiEstimator& estimator, const std::vector<io::Event>& events) {
  std::vector<Estimate> out;
  for (const auto& event : events) estimator.process(event, out);
  estimator.finish(out);
  return out;
}

double rms_error_after(const std::vector<Estimate>& estimates, const StraightDrive& drive,
                       double t0) {
  double sum = 0.0;
  int count = 0;
  for (const Estimate& estimate : estimates) {
    if (estimate.t < t0) continue;
    sum += (estimate.position - drive.centre(estimate.t)).head<2>().squaredNorm();
    ++count;
  }
  return count > 0 ? std::sqrt(sum / count) : INFINITY;
}

// Epochs 1-3 have no track yet (bootstrap, uncompensated; track_min_fixes = 3); T also
// leaves out the first and last values. From epoch 4 on the track gives eq. (2)'s velocity.
constexpr double kFirstTrackedEpoch = 3.5;
// T §I: 1.5 m localisation accuracy is what lane recognition needs.
constexpr double kLaneLevelM = 1.5;

TEST(TogashiEstimator, NoiseFreeDriveIsLaneLevelButNotExact) {
  // GIVEN noise-free drives at 8 m/s (4 seeds of tag phases and packet losses), car centred,
  // tags every 1 m on both edges, 8 antennas, ~25 signals per antenna and window
  double rms_sum = 0.0;
  for (const unsigned seed : {1u, 2u, 3u, 4u}) {
    StraightDrive drive;
    drive.seed = seed;
    drive.build();
    TogashiEstimator estimator(drive.context(), TogashiOptions{});
    // WHEN the estimator runs over the whole stream
    const std::vector<Estimate> estimates = run(estimator, drive.events);
    // THEN there is one finite estimate per second, with velocity once tracked
    ASSERT_EQ(estimates.size(), 10u) << "seed " << seed;
    for (std::size_t k = 0; k < estimates.size(); ++k) {
      EXPECT_DOUBLE_EQ(estimates[k].t, 1.0 + static_cast<double>(k));
      ASSERT_TRUE(estimates[k].position.allFinite());
      EXPECT_TRUE(estimates[k].has_yaw);
      EXPECT_EQ(estimates[k].has_velocity, estimates[k].t > kFirstTrackedEpoch);
    }
    EXPECT_EQ(estimator.summary().epochs_without_fix, 0u);
    rms_sum += rms_error_after(estimates, drive, kFirstTrackedEpoch);
  }
  // AND on average lane-level, but not exact: measured RMS 0.76-1.37 m per seed. Exact ranges
  // give feet of perpendiculars on tag lines (eq. (3)), and the track's velocity, fitted on
  // fixes of that accuracy, errs by up to ~1 m/s, which eq. (2) turns into metres over a 3 s
  // window (docs/methods/togashi.md, Findings).
  EXPECT_LT(rms_sum / 4.0, kLaneLevelM);
}

TEST(TogashiEstimator, StationaryCarWithExactRangesKeepsItsLane) {
  // GIVEN a car at rest (no displacement needed) and exact ranges
  StraightDrive drive;
  drive.speed_mps = 0.0;
  drive.build();
  TogashiOptions options;
  options.compensate_displacement = false;
  options.dead_reckoning_blend = false;
  // One transmit interval, so that every tag in range is heard once (a stopped car gains
  // nothing from the 1 s default, which only limits the age of receptions eq. (2) moves).
  options.reception_window_s = 3.0;
  TogashiEstimator estimator(drive.context(), options);
  const std::vector<Estimate> estimates = run(estimator, drive.events);
  ASSERT_EQ(estimates.size(), 10u);
  // THEN every fix leaves the car in its lane: within (3.5 - 1.5) / 2 = 1 m, the free space
  // each side of a 1.5 m wide car in a 3.5 m lane (T Tab. II, IV). Measured RMS 0.2-0.45 m:
  // the eq. (3) bias alone.
  for (const Estimate& estimate : estimates) {
    EXPECT_LT((estimate.position - drive.centre(estimate.t)).head<2>().norm(), 1.0)
        << "t " << estimate.t;
  }
}

TEST(TogashiEstimator, DisplacementCompensationMattersAtSpeed) {
  // Without eq. (2) the receptions of the last 3 s are smeared over 24 m of road: measured
  // 11-13 m RMS against ~1 m with it.
  StraightDrive drive;
  drive.build();
  TogashiOptions on;
  on.reception_window_s = 3.0;  // one transmit interval: the case eq. (2) matters most for
  TogashiEstimator with(drive.context(), on);
  TogashiOptions off = on;
  off.compensate_displacement = false;
  off.dead_reckoning_blend = false;
  TogashiEstimator without(drive.context(), off);
  const double rms_with = rms_error_after(run(with, drive.events), drive, kFirstTrackedEpoch);
  const double rms_without = rms_error_after(run(without, drive.events), drive, kFirstTrackedEpoch);
  EXPECT_GT(rms_without, 5.0 * rms_with);
}

TEST(TogashiEstimator, RigidFitVariantAndCutOffRun) {
  StraightDrive drive;
  drive.build();
  TogashiOptions options;
  options.centre_method = TogashiCentreMethod::kRigidFit;
  options.distance_cutoff_m = 10.0;  // B of Fig. 10; drops the signals from beyond 10 m
  TogashiEstimator estimator(drive.context(), options);
  const std::vector<Estimate> estimates = run(estimator, drive.events);
  ASSERT_FALSE(estimates.empty());
  std::size_t dropped = 0;
  for (const TogashiEpoch& epoch : estimator.epochs()) dropped += epoch.beyond_cutoff;
  EXPECT_GT(dropped, 0u);
  for (const Estimate& estimate : estimates) {
    ASSERT_TRUE(estimate.position.allFinite());
    ASSERT_TRUE(estimate.has_yaw);
    EXPECT_TRUE(std::isfinite(estimate.yaw));
  }
}

// --- bad input --------------------------------------------------------------------------------

TEST(TogashiEstimator, NoSignalsOrOneSignalGiveNoFixNeverNaN) {
  StraightDrive drive;
  drive.build();
  TogashiEstimator estimator(drive.context(), TogashiOptions{});
  std::vector<Estimate> out;
  // IMU only for 3 s: epochs without any reception.
  for (const auto& event : drive.events) {
    if (std::holds_alternative<io::ImuRecord>(event) && io::event_time(event) < 3.0)
      estimator.process(event, out);
  }
  // Then one single reception per antenna.
  for (int a = 0; a < 8; ++a) estimator.process(io::RfidRecord{3.0, a, 1, -75.0}, out);
  estimator.process(io::ImuRecord{3.5, {0, 0, kGravity}, {0, 0, 0}}, out);
  estimator.process(io::ImuRecord{4.5, {0, 0, kGravity}, {0, 0, 0}}, out);
  estimator.finish(out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(estimator.summary().epochs, 0u);
  EXPECT_EQ(estimator.summary().epochs_without_fix, 4u);  // t = 1, 2, 3, 4
  EXPECT_EQ(estimator.no_fix_reasons().at("no_signals"), 2u);
  EXPECT_EQ(estimator.no_fix_reasons().at("too_few_signals"), 1u);
}

TEST(TogashiEstimator, SilentAntennaGivesNoFixUnlessFewerAntennasAreAllowed) {
  StraightDrive drive;
  drive.build();
  std::vector<io::Event> without_antenna_7;
  for (const auto& event : drive.events) {
    const auto* rfid = std::get_if<io::RfidRecord>(&event);
    if (rfid == nullptr || rfid->antenna != 7) without_antenna_7.push_back(event);
  }
  TogashiEstimator all(drive.context(), TogashiOptions{});  // eq. (5) over all antennas
  EXPECT_TRUE(run(all, without_antenna_7).empty());
  EXPECT_EQ(all.summary().epochs_without_fix, 10u);
  EXPECT_EQ(all.no_fix_reasons().at("antennas_without_position"), 10u);

  TogashiOptions seven;
  seven.min_antennas = 7;
  TogashiEstimator some(drive.context(), seven);
  const std::vector<Estimate> estimates = run(some, without_antenna_7);
  EXPECT_EQ(estimates.size(), 10u);
  EXPECT_EQ(some.summary().epochs_without_fix, 0u);
}

TEST(TogashiEstimator, MissingImuGivesNoFix) {
  StraightDrive drive;
  drive.build();
  std::vector<io::Event> rfid_only;
  for (const auto& event : drive.events) {
    if (std::holds_alternative<io::RfidRecord>(event)) rfid_only.push_back(event);
  }
  TogashiEstimator estimator(drive.context(), TogashiOptions{});
  EXPECT_TRUE(run(estimator, rfid_only).empty());
  EXPECT_GT(estimator.summary().epochs_without_fix, 0u);
  EXPECT_EQ(estimator.no_fix_reasons().at("no_imu"), estimator.summary().epochs_without_fix);
}

TEST(TogashiEstimator, EveryEventIsAccountedFor) {
  StraightDrive drive;
  drive.build();
  TogashiEstimator estimator(drive.context(), TogashiOptions{});
  std::vector<Estimate> out;
  for (const auto& event : drive.events) estimator.process(event, out);
  const double last = io::event_time(drive.events.back());
  estimator.process(io::RfidRecord{last, 0, 999999, -60.0}, out);   // unknown tag
  estimator.process(io::RfidRecord{last, 42, 1, -60.0}, out);       // unknown antenna
  estimator.process(io::RfidRecord{last, 0, 1, NAN}, out);          // bad RSSI
  estimator.process(io::RfidRecord{last - 5.0, 0, 1, -60.0}, out);  // out of order
  estimator.process(io::WheelRecord{last, 8.0}, out);    // used by the zero-velocity detector
  estimator.process(io::CompassRecord{last, 0.1}, out);  // T uses no compass
  estimator.finish(out);
  const RunSummary& summary = estimator.summary();
  // The reasons of the pipeline's one catalogue (event_pipeline.hpp).
  EXPECT_EQ(summary.rejected.at(reasons::kUnknownTag), 1u);
  EXPECT_EQ(summary.rejected.at(reasons::kUnknownAntenna), 1u);
  EXPECT_EQ(summary.rejected.at(reasons::kNonFiniteValue), 1u);
  EXPECT_EQ(summary.rejected.at(reasons::kTimeBackwards), 1u);
  EXPECT_EQ(summary.rejected.size(), 4u) << "valid compass input is ignored, not rejected";
  EXPECT_EQ(summary.ignored.at(reasons::kNotUsedByTogashi), 1u);
  EXPECT_EQ(summary.events_accounted(), drive.events.size() + 6);
}

// --- configuration ----------------------------------------------------------------------------

TEST(TogashiOptions, YamlSetsOptionsAndRejectsUnknownKeysWithTheirLine) {
  const YAML::Node node = YAML::Load(
      "estimation_interval_s: 0.5\n"
      "epsilon_m: 0.05\n"
      "max_exponent: 50\n"
      "centre_method: rigid-fit\n"
      "distance_cutoff_m: 30\n"
      "imu:\n"
      "  tilt_from_accelerometer: false\n");
  const TogashiOptions options = TogashiOptions::from_yaml(node, "cfg.yaml");
  EXPECT_DOUBLE_EQ(options.estimation_interval_s, 0.5);
  EXPECT_DOUBLE_EQ(options.weighting.epsilon_m, 0.05);
  EXPECT_EQ(options.weighting.max_exponent, 50);
  EXPECT_EQ(options.centre_method, TogashiCentreMethod::kRigidFit);
  EXPECT_DOUBLE_EQ(options.distance_cutoff_m, 30.0);
  EXPECT_FALSE(options.imu.tilt_from_accelerometer);

  // The error a configuration gives (a failure when it is accepted).
  auto error_of = [](const char* yaml) {
    try {
      (void)TogashiOptions::from_yaml(YAML::Load(yaml), "cfg.yaml");
    } catch (const Error& error) {
      return error;
    }
    ADD_FAILURE() << "accepted: " << yaml;
    return Error("", 0, "", "none");
  };
  // A complex key is no option name (fuzz/method_config_fuzz.cpp, session 9).
  const Error complex_key = error_of("epsilon_m: 0.05\n? {a: 1}\n: 2\n");
  EXPECT_EQ(complex_key.where().file, "cfg.yaml");
  EXPECT_EQ(complex_key.where().line, 2u);
  const Error unknown = error_of("epsilon_m: 0.05\nepsilonm: 1\n");
  EXPECT_EQ(unknown.where().field, "epsilonm");
  EXPECT_EQ(unknown.where().line, 2u);
  EXPECT_EQ(unknown.where().file, "cfg.yaml");
  EXPECT_EQ(error_of("imu:\n  max_gap: 1\n").where().field, "imu.max_gap");
  EXPECT_THROW((void)TogashiOptions::from_yaml(YAML::Load("epsilon_m: fast\n")), Error);
  EXPECT_THROW((void)TogashiOptions::from_yaml(YAML::Load("centre_method: median\n")), Error);
  try {
    (void)TogashiOptions::from_yaml(YAML::Load("reception_window_s: 3\nepsilon_m: -1\n"),
                                    "cfg.yaml");
    FAIL() << "invalid value accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "epsilon_m");
    EXPECT_EQ(error.where().line, 2u);
  }
  EXPECT_NO_THROW((void)TogashiOptions::from_yaml(YAML::Node()));
}

TEST(TogashiOptions, YamlReadsTheVelocitySourceAndItsTimeConstant) {
  const TogashiOptions defaults;
  EXPECT_EQ(defaults.velocity_source, TogashiVelocitySource::kTrack);  // measured: docs
  const TogashiOptions options = TogashiOptions::from_yaml(
      YAML::Load("velocity_source: imu-propagated\nvelocity_time_constant_s: 2.5\n"));
  EXPECT_EQ(options.velocity_source, TogashiVelocitySource::kImuPropagated);
  EXPECT_DOUBLE_EQ(options.velocity_time_constant_s, 2.5);
  EXPECT_EQ(TogashiOptions::from_yaml(YAML::Load("velocity_source: track\n")).velocity_source,
            TogashiVelocitySource::kTrack);
  try {
    (void)TogashiOptions::from_yaml(YAML::Load("epsilon_m: 0.05\nvelocity_source: gps\n"),
                                    "cfg.yaml");
    FAIL() << "unknown velocity source accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "velocity_source");
    EXPECT_EQ(error.where().line, 2u);
  }
  try {
    (void)TogashiOptions::from_yaml(YAML::Load("velocity_time_constant_s: 0\n"), "cfg.yaml");
    FAIL() << "zero time constant accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "velocity_time_constant_s");
    EXPECT_EQ(error.where().line, 1u);
  }
}

TEST(TogashiEstimator, ImuPropagatedVelocityOnAStraightDriveStaysLaneLevel) {
  // GIVEN the noise-free straight drive at 8 m/s (exact IMU: the carried velocity only keeps
  // the error of the corrections it was made from)
  double rms_sum = 0.0;
  for (const unsigned seed : {1u, 2u, 3u, 4u}) {
    StraightDrive drive;
    drive.seed = seed;
    drive.build();
    TogashiOptions options;
    options.velocity_source = TogashiVelocitySource::kImuPropagated;
    TogashiEstimator estimator(drive.context(), options);
    const std::vector<Estimate> estimates = run(estimator, drive.events);
    // THEN the velocity appears with the first track, as for the track source
    ASSERT_EQ(estimates.size(), 10u) << "seed " << seed;
    for (const Estimate& estimate : estimates)
      EXPECT_EQ(estimate.has_velocity, estimate.t > kFirstTrackedEpoch) << estimate.t;
    rms_sum += rms_error_after(estimates, drive, kFirstTrackedEpoch);
  }
  // AND the error stays lane-level on average (the same bound as the track source above)
  EXPECT_LT(rms_sum / 4.0, kLaneLevelM);
}

TEST(TogashiEstimator, RegistryCreatesItAndContextIsChecked) {
  StraightDrive drive;
  drive.build();
  const auto names = method_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "togashi"), names.end());
  const auto estimator = make_estimator("togashi", drive.context(), YAML::Load("epsilon_m: 0.02"));
  EXPECT_EQ(estimator->name(), "togashi");
  EstimatorContext no_tags = drive.context();
  no_tags.tags = nullptr;
  EXPECT_THROW(TogashiEstimator(no_tags, TogashiOptions{}), Error);
  io::DatasetMeta normalised = drive.meta;
  normalised.rssi_unit = io::RssiUnit::kNormalised255;
  EstimatorContext unit = drive.context();
  unit.meta = &normalised;
  EXPECT_THROW(TogashiEstimator(unit, TogashiOptions{}), Error);  // eq. (1) needs dBm
  TogashiOptions too_many;
  too_many.min_antennas = 9;
  EXPECT_THROW(TogashiEstimator(drive.context(), too_many), Error);
}

}  // namespace
}  // namespace tagnav::estimators

namespace tagnav::estimators {
namespace {

double error_at(const std::vector<Estimate>& estimates, const StraightDrive& drive, double t) {
  for (const Estimate& estimate : estimates) {
    if (estimate.t == t) return (estimate.position - drive.centre(t)).head<2>().norm();
  }
  return INFINITY;
}

// Bootstrap epochs (no track yet) use their receptions uncompensated and lag by about the
// speed times half the 1 s bootstrap window; the third epoch already has two fixes, whose
// velocity carries its fix to t_n (bootstrap_extrapolation). Measured (seeds 1-4, 8 m/s):
// epoch 3 error 1.50 / 1.85 / 0.67 / 1.73 m with it, 5.82 / 7.05 / 4.48 / 6.40 m without;
// the tracked epochs are unchanged (eq. (2) still waits for three fixes).
constexpr double kExtrapolatedBootstrapBoundM = 2.5;
constexpr double kLaggingBootstrapM = 4.0;

TEST(TogashiBootstrap, ExtrapolationUndoesTheLagOfTheBootstrapFixes) {
  for (const unsigned seed : {1u, 2u, 3u, 4u}) {
    // GIVEN the noise-free straight drive at 8 m/s
    StraightDrive drive;
    drive.seed = seed;
    drive.build();
    TogashiOptions off;
    off.bootstrap_extrapolation = false;
    // WHEN the estimator runs with its defaults and without the extrapolation
    TogashiEstimator with(drive.context(), TogashiOptions{});
    TogashiEstimator without(drive.context(), off);
    const std::vector<Estimate> a = run(with, drive.events);
    const std::vector<Estimate> b = run(without, drive.events);
    ASSERT_EQ(a.size(), b.size());
    // THEN only the bootstrap epoch with two earlier fixes (t = 3) moved, from the lag to
    // within the bound
    ASSERT_EQ(with.epochs().size(), 10u);
    for (const TogashiEpoch& epoch : with.epochs())
      EXPECT_EQ(epoch.bootstrap_extrapolated, epoch.t == 3.0) << "seed " << seed << " " << epoch.t;
    EXPECT_GT(error_at(b, drive, 3.0), kLaggingBootstrapM) << "seed " << seed;
    EXPECT_LT(error_at(a, drive, 3.0), kExtrapolatedBootstrapBoundM) << "seed " << seed;
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (a[k].t == 3.0) continue;
      EXPECT_EQ(a[k].position, b[k].position) << "seed " << seed << " t " << a[k].t;
    }
  }
}

// Re-compensating the bootstrap at the first tracked epoch: measured 4-6 fixed-point
// iterations to a change below 1 cm; tracked RMS 1.30 / 0.63 / 1.17 / 0.61 m (seeds 1-4)
// against 1.37 / 0.75 / 1.16 / 0.98 m without (on T's courses it does not help:
// docs/methods/togashi.md, Findings).
constexpr int kRecompensationIterationCap = 10;

TEST(TogashiBootstrap, RecompensationConvergesOnceAndBeatsTheBootstrapFitHere) {
  double rms_with = 0.0;
  double rms_without = 0.0;
  for (const unsigned seed : {1u, 2u, 3u, 4u}) {
    // GIVEN the noise-free straight drive
    StraightDrive drive;
    drive.seed = seed;
    drive.build();
    TogashiOptions options;
    options.recompensate_bootstrap = true;
    options.recompensation_max_iterations = kRecompensationIterationCap;
    // WHEN the estimator re-compensates its bootstrap epochs
    TogashiEstimator with(drive.context(), options);
    TogashiEstimator without(drive.context(), TogashiOptions{});
    const std::vector<Estimate> a = run(with, drive.events);
    const std::vector<Estimate> b = run(without, drive.events);
    ASSERT_EQ(a.size(), 10u);
    // THEN it happens exactly once, at the first tracked epoch, and reaches the tolerance
    // before the iteration cap
    int epochs_recompensated = 0;
    for (const TogashiEpoch& epoch : with.epochs()) {
      if (epoch.recompensation_iterations == 0) continue;
      ++epochs_recompensated;
      EXPECT_DOUBLE_EQ(epoch.t, 4.0) << "seed " << seed;
      EXPECT_LT(epoch.recompensation_iterations, kRecompensationIterationCap) << "seed " << seed;
      EXPECT_LT(epoch.recompensation_change_m, options.recompensation_tolerance_m);
    }
    EXPECT_EQ(epochs_recompensated, 1) << "seed " << seed;
    // AND the bootstrap epochs' own estimates are unchanged (causal: they were already out)
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(a[k].position, b[k].position) << seed;
    rms_with += rms_error_after(a, drive, kFirstTrackedEpoch);
    rms_without += rms_error_after(b, drive, kFirstTrackedEpoch);
  }
  // AND on this drive the tracked epochs are better on average than from the bootstrap fit
  EXPECT_LT(rms_with, rms_without);
}

TEST(TogashiBootstrap, CompensatedOnlyTrackDropsBootstrapFixesOnlyOnceThreeCompensatedExist) {
  // GIVEN the noise-free straight drive; fixes at t = 1, 2, 3 are bootstrap fixes, those from
  // t = 4 on compensated, so the 5 s track window holds three compensated fixes first at t = 7
  StraightDrive drive;
  drive.build();
  TogashiOptions options;
  options.track_compensated_only = true;
  TogashiEstimator with(drive.context(), options);
  TogashiEstimator without(drive.context(), TogashiOptions{});
  const std::vector<Estimate> a = run(with, drive.events);
  const std::vector<Estimate> b = run(without, drive.events);
  ASSERT_EQ(a.size(), 10u);
  ASSERT_EQ(b.size(), 10u);
  // THEN the estimates are the defaults' bit for bit before t = 7 and differ from then on
  constexpr double kFirstEpochWithThreeCompensatedFixes = 7.0;
  bool any_differs = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].t < kFirstEpochWithThreeCompensatedFixes) {
      EXPECT_EQ(a[k].position, b[k].position) << a[k].t;
    } else {
      any_differs = any_differs || a[k].position != b[k].position;
    }
  }
  EXPECT_TRUE(any_differs);
  // AND it stays lane-level
  EXPECT_LT(rms_error_after(a, drive, kFirstTrackedEpoch), kLaneLevelM);
}

TEST(TogashiOptions, YamlReadsTheBootstrapOptions) {
  const TogashiOptions defaults;
  EXPECT_TRUE(defaults.bootstrap_extrapolation);       // measured: docs/methods/togashi.md
  EXPECT_DOUBLE_EQ(defaults.reception_window_s, 1.0);  // T = 1 s; measured, same page
  EXPECT_FALSE(defaults.recompensate_bootstrap);
  EXPECT_FALSE(defaults.track_compensated_only);
  const TogashiOptions options = TogashiOptions::from_yaml(
      YAML::Load("bootstrap_extrapolation: false\nrecompensate_bootstrap: true\n"
                 "recompensation_max_iterations: 4\nrecompensation_tolerance_m: 0.05\n"
                 "track_compensated_only: true\n"));
  EXPECT_FALSE(options.bootstrap_extrapolation);
  EXPECT_TRUE(options.recompensate_bootstrap);
  EXPECT_EQ(options.recompensation_max_iterations, 4);
  EXPECT_DOUBLE_EQ(options.recompensation_tolerance_m, 0.05);
  EXPECT_TRUE(options.track_compensated_only);
  try {
    (void)TogashiOptions::from_yaml(
        YAML::Load("recompensate_bootstrap: true\nrecompensation_max_iterations: 0\n"), "cfg.yaml");
    FAIL() << "zero iterations accepted";
  } catch (const Error& error) {
    EXPECT_EQ(error.where().field, "recompensation_max_iterations");
    EXPECT_EQ(error.where().line, 2u);
  }
  EXPECT_THROW((void)TogashiOptions::from_yaml(YAML::Load("recompensation_tolerance_m: 0\n")),
               Error);
}

}  // namespace
}  // namespace tagnav::estimators

namespace tagnav::estimators {
namespace {

TEST(TogashiUncertainty, TrackedEpochsStateACovarianceThatCoversTheError) {
  // 95 % ellipse: NEES <= chi-square(2) 0.95 quantile.
  constexpr double kNees95 = 5.991464547107979;
  int tracked = 0;
  int inside = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u}) {
    StraightDrive drive;
    drive.seed = seed;
    drive.build();
    TogashiEstimator estimator(drive.context(), TogashiOptions{});
    const std::vector<Estimate> estimates = run(estimator, drive.events);
    for (const Estimate& estimate : estimates) {
      // THEN a bootstrap epoch (no track, its lag unknown) states no covariance, a tracked one
      // a symmetric positive-definite one
      ASSERT_EQ(estimate.has_covariance, estimate.has_velocity) << "t " << estimate.t;
      if (!estimate.has_covariance) continue;
      const Eigen::Matrix2d& p = estimate.covariance;
      EXPECT_DOUBLE_EQ(p(0, 1), p(1, 0));
      ASSERT_GT(p.determinant(), 0.0);
      ASSERT_GT(p.trace(), 0.0);
      const Eigen::Vector2d error = (estimate.position - drive.centre(estimate.t)).head<2>();
      ++tracked;
      inside += error.dot(p.inverse() * error) <= kNees95 ? 1 : 0;
    }
  }
  // AND it covers the error of these noise-free drives as often as a 95 % ellipse should, or
  // more (the antennas' spread about the body, not divided by their number, with the track's
  // velocity error times the reception age: measured 28 of 28 inside, conservative here)
  ASSERT_GT(tracked, 20);
  EXPECT_GE(static_cast<double>(inside) / tracked, 0.85) << inside << " of " << tracked;
}

}  // namespace
}  // namespace tagnav::estimators
