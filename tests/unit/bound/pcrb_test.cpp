// The PCRB of a drive: validation (b) the snapshot CRLB against a brute-force numerical
// Fisher matrix, and the invariants (SPD, finite, monotone in tags and antennas, smoothing
// <= filtering), the CSV round trip and the input errors.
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

TEST(SnapshotBound, EqualsBruteForceFisherMatrixOfTheFullDensity) {
  // GIVEN a stationary car (yaw 0.4 rad) with 4 antennas and every reading at t = 0, under a
  // non-Gaussian channel (shadowing + Rician fading + outliers)
  DriveSpec spec;
  spec.speed_mps = 0.0;
  spec.duration_s = 1.0;
  spec.yaw_rad = 0.4;
  spec.tags_from_m = -8.0;
  spec.tags_to_m = 8.0;
  io::Dataset d = make_drive(spec);
  d.rfid.clear();
  for (std::size_t a = 0; a < spec.antennas.size(); ++a) {
    for (const auto& tag : d.tags.tags()) d.rfid.push_back({0.0, static_cast<int>(a), tag.id, -70});
  }
  ChannelInformation info = gaussian_information(2.0);
  info.channel.fading = sim::FadingModel::kRician;
  info.channel.rician_k_db = 6.0;
  info.channel.outlier_probability = 0.1;
  info.channel.outlier_sigma_db = 10.0;
  BoundOptions options;
  options.start_position_sigma_m = 5.0;
  options.start_yaw_sigma_rad = 0.5;
  // WHEN the bound is computed
  const BoundResult result = compute_bound(d, info, options);
  ASSERT_FALSE(result.epochs.empty());
  const EpochBound& e = result.epochs.front();
  ASSERT_EQ(e.t, 0.0);

  // THEN it equals the inverse of the brute-force Fisher matrix of θ = (pe, pn, ψ): the
  // score of the full log-likelihood by central differences in θ, its outer product
  // integrated over each reading's density (trapezoid on a 0.01 dB grid; readings are
  // independent, so the expectation of the sum is the sum of the expectations), plus the
  // prior information.
  const RssiNoiseDensity density(info.channel, false);
  const Eigen::Vector3d theta0(0.0, 0.0, spec.yaw_rad);
  auto mean_rssi = [&](const Eigen::Vector3d& theta, const Eigen::Vector3d& lever,
                       const Eigen::Vector3d& tag) {
    const double c = std::cos(theta.z()), s = std::sin(theta.z());
    const Eigen::Vector3d antenna(theta.x() + c * lever.x() - s * lever.y(),
                                  theta.y() + s * lever.x() + c * lever.y(), lever.z());
    return info.channel.r1_dbm - 20.0 * std::log10((antenna - tag).norm());
  };
  constexpr double kThetaStep = 1e-5;  // [m, rad]: μ changes by < 1e-4 dB, inside a grid cell
  constexpr double kGridDb = 0.01;
  Eigen::Matrix3d fisher = Eigen::Matrix3d::Zero();
  for (const auto& reading : d.rfid) {
    const Eigen::Vector3d lever = spec.antennas[static_cast<std::size_t>(reading.antenna)];
    const Eigen::Vector3d tag = d.tags.find(reading.tag_id)->position_enu;
    const double mu0 = mean_rssi(theta0, lever, tag);
    for (double x = -90.0; x <= 60.0; x += kGridDb) {
      const double p = density.density(x);
      if (p < 1e-14) continue;
      const double r = mu0 + x;
      Eigen::Vector3d score;
      for (int i = 0; i < 3; ++i) {
        Eigen::Vector3d step = Eigen::Vector3d::Zero();
        step(i) = kThetaStep;
        score(i) = (std::log(density.density(r - mean_rssi(theta0 + step, lever, tag))) -
                    std::log(density.density(r - mean_rssi(theta0 - step, lever, tag)))) /
                   (2.0 * kThetaStep);
      }
      fisher += p * kGridDb * score * score.transpose();
    }
  }
  fisher(0, 0) += 1.0 / 25.0;
  fisher(1, 1) += 1.0 / 25.0;
  fisher(2, 2) += 1.0 / 0.25;
  const Eigen::Matrix3d P = fisher.inverse();
  const Eigen::Vector2d along(std::cos(spec.yaw_rad), std::sin(spec.yaw_rad));
  const Eigen::Vector2d cross(-along.y(), along.x());
  const double along_m = std::sqrt(along.dot(P.topLeftCorner<2, 2>() * along));
  const double cross_m = std::sqrt(cross.dot(P.topLeftCorner<2, 2>() * cross));
  // Quadrature and grid interpolation of the density: ~1e-3 relative.
  constexpr double kRelative = 3e-3;
  EXPECT_NEAR(e.along_m / along_m, 1.0, kRelative);
  EXPECT_NEAR(e.cross_m / cross_m, 1.0, kRelative);
  EXPECT_NEAR(e.horizontal_m / std::sqrt(P(0, 0) + P(1, 1)), 1.0, kRelative);
  EXPECT_NEAR(e.yaw_rad / std::sqrt(P(2, 2)), 1.0, kRelative);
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
  EXPECT_LT(r.rms_horizontal_m, 1.0);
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
