// The PCRB of a drive: the invariants (SPD, finite, monotone in tags and antennas,
// smoothing <= filtering), batching, the CSV round trip and the input errors. Validation (b)
// is in snapshot_bound_slow_test.cpp, (c) in efficient_estimator_slow_test.cpp.
#include "tagnav/bound/pcrb.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "drive.hpp"
#include "tagnav/bound/rssi_density.hpp"
#include "tagnav/core/error.hpp"

namespace tagnav::bound {
namespace {

using testing::DriveSpec;
using testing::make_drive;

ChannelInformation gaussian_information(double sigma_db) {
  ChannelInformation info;
  info.channel.shadowing_sigma_db = sigma_db;
  info.channel.r1_spread_db = 0.0;
  info.channel.fading = sim::FadingModel::kNone;
  info.channel.quantisation_step = 0.0;
  info.sensors.imu.rate_hz = 100.0;
  info.sensors.imu.accel_noise_mps2 = 0.05;
  info.sensors.imu.gyro_noise_radps = 0.005;
  info.source = "test";
  return info;
}

BoundResult bound_of(const DriveSpec& spec, const BoundOptions& options = {}) {
  return compute_bound(make_drive(spec), gaussian_information(2.0), options);
}

constexpr double kRoundOff = 1e-9;  // [m] covariance round-off over ~10^4 steps

TEST(Bound, IsFiniteRotationInvariantAndSmoothingNotAboveFiltering) {
  const BoundResult r = bound_of(DriveSpec{});
  ASSERT_EQ(r.epochs.size(), 101u);
  for (const auto& e : r.epochs) {
    ASSERT_TRUE(std::isfinite(e.horizontal_m) && std::isfinite(e.smooth_horizontal_m));
    EXPECT_GT(e.cross_m, 0.0);
    EXPECT_GT(e.smooth_cross_m, 0.0);
    // along^2 + cross^2 = trace: the 2x2 block is a symmetric PSD matrix in any rotation.
    EXPECT_NEAR(std::hypot(e.along_m, e.cross_m), e.horizontal_m, kRoundOff);
    EXPECT_LE(e.smooth_horizontal_m, e.horizontal_m + kRoundOff);
    EXPECT_LE(e.smooth_cross_m, e.cross_m + kRoundOff);
  }
  EXPECT_NEAR(r.epochs.back().smooth_horizontal_m, r.epochs.back().horizontal_m, kRoundOff);
  EXPECT_GT(r.epochs.front().horizontal_m, 4.0);  // the 3 m per-axis prior, before any reading
  // The readings bring the bound an order of magnitude below the prior by the end.
  EXPECT_LT(r.epochs.back().horizontal_m, 0.1 * r.epochs.front().horizontal_m);
  EXPECT_LT(r.smooth_rms_horizontal_m, r.rms_horizontal_m);
  EXPECT_GT(r.readings_used, 0u);
  EXPECT_EQ(r.readings_skipped, 0u);
}

TEST(Bound, DecreasesWithMoreAntennasAndMoreTags) {
  BoundOptions after_prior;  // the RMS after the first second, where the prior dominates
  after_prior.summary_start_s = 1.0;
  after_prior.summary_end_s = 10.0;
  DriveSpec one;
  one.antennas = {{1.5, 0.7, 0.5}};
  const BoundResult r1 = bound_of(one, after_prior);
  const BoundResult r4 = bound_of(DriveSpec{}, after_prior);
  DriveSpec dense;
  dense.tag_spacing_m = 2.0;  // a superset of the 4 m layout
  const BoundResult r_dense = bound_of(dense, after_prior);
  ASSERT_EQ(r1.epochs.size(), r4.epochs.size());
  ASSERT_EQ(r_dense.epochs.size(), r4.epochs.size());
  for (std::size_t k = 0; k < r4.epochs.size(); ++k) {
    EXPECT_LE(r4.epochs[k].horizontal_m, r1.epochs[k].horizontal_m + kRoundOff);
    EXPECT_LE(r4.epochs[k].smooth_horizontal_m, r1.epochs[k].smooth_horizontal_m + kRoundOff);
    EXPECT_LE(r_dense.epochs[k].horizontal_m, r4.epochs[k].horizontal_m + kRoundOff);
  }
  // Information adds: 4 antennas see 4x the readings (the bound falls ~1/sqrt(4) where the
  // readings dominate), twice the tags ~1/sqrt(2).
  EXPECT_LT(r4.rms_horizontal_m, 0.8 * r1.rms_horizontal_m)
      << r4.rms_horizontal_m << " vs " << r1.rms_horizontal_m;
  EXPECT_LT(r_dense.rms_horizontal_m, 0.9 * r4.rms_horizontal_m)
      << r_dense.rms_horizontal_m << " vs " << r4.rms_horizontal_m;
}

TEST(Bound, BatchingAgreesWithEveryMeasurementAtItsOwnTime) {
  // Readings every 0.13 s (off the 0.05 s batch grid), wheel at 100 Hz, compass at 10 Hz.
  DriveSpec spec;
  spec.duration_s = 4.0;
  spec.reading_period_s = 0.13;
  spec.wheel_rate_hz = 100.0;
  spec.compass_rate_hz = 10.0;
  ChannelInformation info = gaussian_information(2.0);
  info.sensors.wheel.noise_mps = 0.1;
  info.sensors.wheel.scale_factor_sigma = 0.01;
  info.sensors.compass.noise_rad = 0.02;
  info.sensors.compass.bias_sigma_rad = 0.05;
  BoundOptions exact;
  exact.batch_s = 0.0;
  const BoundResult a = compute_bound(make_drive(spec), info, exact);
  const BoundResult b = compute_bound(make_drive(spec), info, {});
  ASSERT_EQ(a.epochs.size(), b.epochs.size());
  // The neglected process noise over <= 50 ms gaps: 0.05 m/s^2 white acceleration moves
  // the speed by ~1e-3 m/s, far below the bound's own scale (~0.1 m): 1 % per epoch.
  for (std::size_t k = 0; k < a.epochs.size(); ++k) {
    EXPECT_NEAR(b.epochs[k].horizontal_m / a.epochs[k].horizontal_m, 1.0, 0.01) << k;
    EXPECT_NEAR(b.epochs[k].smooth_horizontal_m / a.epochs[k].smooth_horizontal_m, 1.0, 0.01);
  }
  EXPECT_NEAR(b.rms_horizontal_m / a.rms_horizontal_m, 1.0, 2e-3);
}

TEST(Bound, RfidOffLeavesDeadReckoningGrowth) {
  BoundOptions options;
  options.use_rfid = false;
  const BoundResult r = bound_of(DriveSpec{}, options);
  for (std::size_t k = 1; k < r.epochs.size(); ++k) {
    EXPECT_GE(r.epochs[k].horizontal_m, r.epochs[k - 1].horizontal_m - kRoundOff);
  }
  EXPECT_EQ(r.readings_used, 0u);
}

// GNSS fixes of the true position every second, σ per axis kGnssSigma, on the drive without
// its tags (use_rfid false): what a GNSS-aided dead-reckoning drive gives the bound.
constexpr double kGnssSigma = 1.5;  // [m]
io::Dataset with_gnss(io::Dataset d) {
  for (double t = 0.0; t <= 10.0 + 1e-9; t += 1.0) {
    io::GnssRecord fix;
    fix.t = t;
    fix.position = testing::position_at(DriveSpec{}, t);
    fix.sigma_h_m = kGnssSigma;
    d.gnss.push_back(fix);
  }
  return d;
}

TEST(Bound, GnssFixAtTheStartCombinesWithThePriorPerAxis) {
  // GIVEN the prior σ0 = 3 m per axis and a fix at t = 0 (no other measurement at t = 0)
  BoundOptions options;
  options.use_rfid = false;
  const BoundResult r =
      compute_bound(with_gnss(make_drive(DriveSpec{})), gaussian_information(2.0), options);
  // THEN the first epoch's per-axis variance is 1 / (1/σ0² + 1/σ²): information adds
  const double sigma0 = options.start_position_sigma_m;
  const double per_axis = 1.0 / (1.0 / (sigma0 * sigma0) + 1.0 / (kGnssSigma * kGnssSigma));
  ASSERT_FALSE(r.epochs.empty());
  EXPECT_NEAR(r.epochs.front().horizontal_m, std::sqrt(2.0 * per_axis), 1e-12);
  EXPECT_EQ(r.gnss_fixes_used, 11u);
}

TEST(Bound, GnssStopsTheDeadReckoningGrowthAndCanBeLeftOut) {
  BoundOptions options;
  options.use_rfid = false;
  const io::Dataset d = with_gnss(make_drive(DriveSpec{}));
  const BoundResult aided = compute_bound(d, gaussian_information(2.0), options);
  options.use_gnss = false;
  const BoundResult unaided = compute_bound(d, gaussian_information(2.0), options);
  EXPECT_EQ(unaided.gnss_fixes_used, 0u);
  // Eleven fixes of σ per axis: the end is below one fix's horizontal σ, and far below dead
  // reckoning alone (which only grows from the 3 m prior).
  EXPECT_LT(aided.epochs.back().horizontal_m, std::sqrt(2.0) * kGnssSigma);
  EXPECT_GT(unaided.epochs.back().horizontal_m, std::sqrt(2.0) * options.start_position_sigma_m);
  for (std::size_t k = 0; k < aided.epochs.size(); ++k) {
    EXPECT_LE(aided.epochs[k].horizontal_m, unaided.epochs[k].horizontal_m + kRoundOff);
    EXPECT_LE(aided.epochs[k].smooth_horizontal_m, aided.epochs[k].horizontal_m + kRoundOff);
  }
}

TEST(Bound, CorrelatedGnssFixesCountOnlyWhatIsNewInThem) {
  // GIVEN the eleven fixes (1 s apart) of a receiver whose error is first-order Gauss–Markov
  // with τ = 20 s (the simulator's model; gnss_outage_dr's τ), against the same fixes white
  BoundOptions options;
  options.use_rfid = false;
  const io::Dataset d = with_gnss(make_drive(DriveSpec{}));
  ChannelInformation white = gaussian_information(2.0);
  white.sensors.gnss.present = true;
  white.sensors.gnss.noise_h_m = kGnssSigma;
  ChannelInformation correlated = white;
  constexpr double kTau = 20.0;
  correlated.sensors.gnss.correlation_time_s = kTau;
  const BoundResult w = compute_bound(d, white, options);
  const BoundResult c = compute_bound(d, correlated, options);
  ASSERT_EQ(c.epochs.size(), w.epochs.size());
  ASSERT_EQ(c.gnss_fixes_used, 11u);
  // THEN the first fix counts as much either way (nothing is shared yet; the correlated row
  // keeps a white 1 % of σ: a relative 1e-4 in variance)
  EXPECT_NEAR(c.epochs.front().horizontal_m, w.epochs.front().horizontal_m,
              1e-3 * w.epochs.front().horizontal_m);
  // AND later fixes count less: at each fix the per-axis variance lies between what N fixes
  // of a position that does not move at all would give — GLS of an AR(1) with the prior,
  // 1 / (1/σ0² + (N(1 − ρ) + 2ρ) / (σ² (1 + ρ))), ρ = e^(−1 s/τ) — and one fix alone (σ²)
  const double sigma0 = options.start_position_sigma_m;
  const double rho = std::exp(-1.0 / kTau);
  for (int n = 2; n <= 11; ++n) {
    const auto wk = w.at(static_cast<double>(n - 1));
    const auto ck = c.at(static_cast<double>(n - 1));
    ASSERT_TRUE(wk && ck);
    const double gls =
        1.0 / (1.0 / (sigma0 * sigma0) +
               (n * (1.0 - rho) + 2.0 * rho) / (kGnssSigma * kGnssSigma * (1.0 + rho)));
    const double per_axis = ck->horizontal_m * ck->horizontal_m / 2.0;
    EXPECT_GT(ck->horizontal_m, wk->horizontal_m) << n;
    EXPECT_GE(per_axis, gls * (1.0 - 1e-6)) << n;
    EXPECT_LE(per_axis, kGnssSigma * kGnssSigma) << n;
  }
}

TEST(Bound, SummaryWindowAndInterpolation) {
  BoundOptions options;
  options.summary_start_s = 5.0;
  options.summary_end_s = 10.0;
  const BoundResult windowed = bound_of(DriveSpec{}, options);
  const BoundResult whole = bound_of(DriveSpec{});
  EXPECT_LT(windowed.rms_horizontal_m, whole.rms_horizontal_m);  // the prior is outside
  const auto mid = whole.at(5.05);
  ASSERT_TRUE(mid.has_value());
  const auto a = whole.at(5.0), b = whole.at(5.1);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(mid->horizontal_m, 0.5 * (a->horizontal_m + b->horizontal_m), 1e-12);
  EXPECT_FALSE(whole.at(-0.1).has_value());
  EXPECT_FALSE(whole.at(10.5).has_value());
}

TEST(Bound, CsvRoundTrip) {
  const BoundResult r = bound_of(DriveSpec{});
  const auto path = std::filesystem::temp_directory_path() / "tagnav_bound_roundtrip.csv";
  write_bound_csv(r, path.string());
  const BoundResult back = read_bound_csv(path.string());
  ASSERT_EQ(back.epochs.size(), r.epochs.size());
  for (std::size_t k = 0; k < r.epochs.size(); ++k) {
    EXPECT_NEAR(back.epochs[k].t, r.epochs[k].t, 1e-6);
    EXPECT_NEAR(back.epochs[k].cross_m, r.epochs[k].cross_m, 1e-5 * r.epochs[k].cross_m);
    EXPECT_EQ(back.epochs[k].readings, r.epochs[k].readings);
  }
  EXPECT_NEAR(back.rms_horizontal_m, r.rms_horizontal_m, 1e-5 * r.rms_horizontal_m);
  EXPECT_EQ(back.source, "test");
  std::filesystem::remove(path);
}

TEST(Bound, BadCsvNamesLineAndField) {
  const auto path = std::filesystem::temp_directory_path() / "tagnav_bound_bad.csv";
  {
    std::ofstream out(path);
    out << "# tagnav bound v1\n"
           "t,along_m,cross_m,horizontal_m,smooth_along_m,smooth_cross_m,smooth_horizontal_m,"
           "speed_mps,yaw_rad,readings\n"
           "0.0,1,1,1.4,1,1,1.4,0.1,0.01,0\n"
           "0.1,1,x,1.4,1,1,1.4,0.1,0.01,0\n";
  }
  try {
    (void)read_bound_csv(path.string());
    FAIL() << "expected tagnav::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().line, 4u);
    EXPECT_EQ(e.where().field, "cross_m");
  }
  std::filesystem::remove(path);
}

TEST(Bound, InputErrors) {
  io::Dataset d = make_drive(DriveSpec{});
  d.groundtruth.clear();
  try {
    (void)compute_bound(d, gaussian_information(2.0), {});
    FAIL() << "expected tagnav::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().field, "groundtruth");
  }
  BoundOptions bad;
  bad.epoch_interval_s = 0.0;
  EXPECT_THROW(bad.validate(), Error);
  io::Dataset unknown = make_drive(DriveSpec{});
  unknown.rfid.push_back({9.9, 0, 99999, -70.0});  // a tag not in tags.csv: counted, skipped
  const BoundResult r = compute_bound(unknown, gaussian_information(2.0), {});
  EXPECT_EQ(r.readings_skipped, 1u);
}

TEST(ChannelInformation, ConfigOverridesAndRejectsUnknownKeys) {
  const auto path = std::filesystem::temp_directory_path() / "tagnav_bound_config.yaml";
  {
    std::ofstream out(path);
    out << "channel:\n  profile: togashi\n  shadowing_sigma_db: 3.5\nsensors:\n  wheel:\n"
           "    noise_mps: 0.2\nr1_known: true\n";
  }
  const ChannelInformation info = read_channel_information(path.string(), {});
  EXPECT_EQ(info.channel.shadowing_sigma_db, 3.5);
  EXPECT_EQ(info.channel.air_time_s, 0.013);  // from the togashi profile
  EXPECT_EQ(info.sensors.wheel.noise_mps, 0.2);
  EXPECT_TRUE(info.r1_known);
  {
    std::ofstream out(path);
    out << "channel:\n  shadowing_sigma_db: 3.5\n  shadowing_sigma: 2\n";
  }
  try {
    (void)read_channel_information(path.string(), {});
    FAIL() << "expected tagnav::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, path.string());
    EXPECT_EQ(e.where().line, 3u);
    EXPECT_EQ(e.where().field, "channel.shadowing_sigma");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace tagnav::bound
