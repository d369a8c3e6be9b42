// Validation (b) of docs/bound.md: the snapshot CRLB equals a brute-force numerical Fisher
// matrix of the full log-likelihood (label `slow`: ~1 s in Release, over a minute unoptimised
// under ASan, where it checks numbers rather than memory safety).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "drive.hpp"
#include "tagnav/bound/pcrb.hpp"
#include "tagnav/bound/rssi_density.hpp"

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

}  // namespace
}  // namespace tagnav::bound
