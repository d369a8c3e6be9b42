// Validation (c) of docs/bound.md: on a mildly nonlinear case (RSSI ranging from 4
// antennas, IMU-driven motion) an EKF is nearly efficient, so its Monte-Carlo error must
// come within a few percent of the PCRB computed for the same drive and noise. Label `slow`
// (0.6 s in Release; minutes unoptimised under ASan, where it checks numbers, not memory).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

#include "drive.hpp"
#include "tagnav/bound/pcrb.hpp"

namespace tagnav::bound {
namespace {

using testing::DriveSpec;
using testing::make_drive;

constexpr double kRssiSigmaDb = 2.0;
constexpr double kAccelSigma = 0.05;  // per 100 Hz sample [m/s^2]
constexpr double kGyroSigma = 0.005;  // per sample [rad/s]
constexpr double kR1 = -70.0;

using State = Eigen::Vector4d;  // pe, pn, v, ψ
using Cov = Eigen::Matrix4d;

double mean_rssi(const State& x, const Eigen::Vector3d& lever, const Eigen::Vector3d& tag,
                 Eigen::RowVector4d* H) {
  const double c = std::cos(x(3)), s = std::sin(x(3));
  const Eigen::Vector3d a(x(0) + c * lever.x() - s * lever.y(),
                          x(1) + s * lever.x() + c * lever.y(), lever.z());
  const Eigen::Vector3d delta = a - tag;
  const double d2 = delta.squaredNorm();
  if (H != nullptr) {
    const double k = -20.0 / std::log(10.0) / d2;
    const Eigen::Vector2d dyaw(-s * lever.x() - c * lever.y(), c * lever.x() - s * lever.y());
    *H << k * delta.x(), k * delta.y(), 0.0, k * (delta.x() * dyaw.x() + delta.y() * dyaw.y());
  }
  return kR1 - 10.0 * std::log10(d2);
}

TEST(EfficientEstimator, EkfMonteCarloErrorWithinAFewPercentOfTheBound) {
  // GIVEN a 10 s straight drive at 10 m/s, tags every 4 m on both edges, 4 antennas
  DriveSpec spec;
  spec.reading_period_s = 0.2;
  const io::Dataset drive = make_drive(spec);
  ChannelInformation info;
  info.channel.shadowing_sigma_db = kRssiSigmaDb;
  info.channel.r1_spread_db = 0.0;
  info.channel.fading = sim::FadingModel::kNone;
  info.channel.quantisation_step = 0.0;
  info.channel.r1_dbm = kR1;
  info.sensors.imu.rate_hz = spec.imu_rate_hz;
  info.sensors.imu.accel_noise_mps2 = kAccelSigma;
  info.sensors.imu.gyro_noise_radps = kGyroSigma;
  BoundOptions options;
  options.start_position_sigma_m = 1.0;
  options.start_speed_sigma_mps = 0.3;
  options.start_yaw_sigma_rad = 0.05;
  options.max_step_s = 0.01;  // the EKF's own IMU step
  options.batch_s = 0.0;      // every reading at its own time, as the EKF
  const BoundResult bound = compute_bound(drive, info, options);

  // WHEN an EKF with the same model runs over many noise draws (fixed seed)
  constexpr int kRuns = 300;
  constexpr double kDt = 0.01;
  constexpr int kSteps = 1000;
  constexpr int kFirstEpochStep = 200;  // compare over 2-10 s
  std::mt19937_64 random(1998);
  std::normal_distribution<double> normal;
  Cov P0 = Cov::Zero();
  P0.diagonal() << 1.0, 1.0, 0.09, 0.0025;
  double error_sum = 0.0;
  double bound_sum = 0.0;
  std::vector<double> run_mse;
  std::size_t next_reading = 0;
  for (int run = 0; run < kRuns; ++run) {
    State truth(spec.start_x_m, 0.0, spec.speed_mps, 0.0);
    State x = truth;
    x(0) += normal(random);
    x(1) += normal(random);
    x(2) += 0.3 * normal(random);
    x(3) += 0.05 * normal(random);
    Cov P = P0;
    next_reading = 0;
    double run_sum = 0.0;
    int run_count = 0;
    for (int k = 1; k <= kSteps; ++k) {
      const double t = k * kDt;
      // Inputs: the true acceleration and yaw rate are zero; the IMU adds white noise.
      const double a = kAccelSigma * normal(random);
      const double w = kGyroSigma * normal(random);
      const double c = std::cos(x(3)), s = std::sin(x(3));
      Cov F = Cov::Identity();
      F(0, 2) = c * kDt;
      F(0, 3) = -x(2) * s * kDt;
      F(1, 2) = s * kDt;
      F(1, 3) = x(2) * c * kDt;
      x(0) += x(2) * c * kDt;
      x(1) += x(2) * s * kDt;
      x(2) += a * kDt;
      x(3) += w * kDt;
      Cov Q = Cov::Zero();
      Q(2, 2) = kAccelSigma * kAccelSigma * kDt * kDt;
      Q(3, 3) = kGyroSigma * kGyroSigma * kDt * kDt;
      P = F * P * F.transpose() + Q;
      truth(0) = spec.start_x_m + spec.speed_mps * t;
      while (next_reading < drive.rfid.size() && drive.rfid[next_reading].t <= t + 1e-9) {
        const auto& r = drive.rfid[next_reading++];
        const Eigen::Vector3d lever = spec.antennas[static_cast<std::size_t>(r.antenna)];
        const Eigen::Vector3d tag = drive.tags.find(r.tag_id)->position_enu;
        const double z = mean_rssi(truth, lever, tag, nullptr) + kRssiSigmaDb * normal(random);
        Eigen::RowVector4d H;
        const double predicted = mean_rssi(x, lever, tag, &H);
        const double S = H * P * H.transpose() + kRssiSigmaDb * kRssiSigmaDb;
        const Eigen::Vector4d K = P * H.transpose() / S;
        x += K * (z - predicted);
        P = (Cov::Identity() - K * H) * P;
        P = 0.5 * (P + P.transpose());
      }
      if (k >= kFirstEpochStep && k % 10 == 0) {
        const double e2 = (x.head<2>() - truth.head<2>()).squaredNorm();
        error_sum += e2;
        run_sum += e2;
        ++run_count;
        if (run == 0) {
          const auto b = bound.at(t);
          ASSERT_TRUE(b.has_value());
          bound_sum += b->horizontal_m * b->horizontal_m;
        }
      }
    }
    run_mse.push_back(run_sum / run_count);
  }
  // THEN the RMS error over runs and epochs is the bound's RMS within a few percent
  const int epochs = (kSteps - kFirstEpochStep) / 10 + 1;
  const double rms_error = std::sqrt(error_sum / (kRuns * epochs));
  const double rms_bound = std::sqrt(bound_sum / epochs);
  double mean = 0.0, var = 0.0;
  for (double m : run_mse) mean += m / kRuns;
  for (double m : run_mse) var += (m - mean) * (m - mean) / (kRuns - 1);
  const double relative_se = 0.5 * std::sqrt(var / kRuns) / mean;  // of the RMS
  RecordProperty("rms_error_m", std::to_string(rms_error));
  RecordProperty("rms_bound_m", std::to_string(rms_bound));
  // 5 %: the EKF's linearisation loss on this geometry is < 1 %; the Monte-Carlo standard
  // error of the RMS (1.5 % with 300 runs; the seed is fixed) must itself stay well below
  // the tolerance for the check to mean something.
  EXPECT_LT(relative_se, 0.02);
  std::printf("EKF rms %.4f m, bound %.4f m, ratio %.4f, MC se %.4f\n", rms_error, rms_bound,
              rms_error / rms_bound, relative_se);
  EXPECT_NEAR(rms_error / rms_bound, 1.0, 0.05)
      << "rms error " << rms_error << " bound " << rms_bound << " (MC se " << relative_se << ")";
  EXPECT_GT(rms_error, rms_bound * (1.0 - 3.0 * relative_se));  // no estimator beats the bound
}

}  // namespace
}  // namespace tagnav::bound
