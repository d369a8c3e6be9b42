// Filter timings for the Song methods (docs/performance.md "## Filters"): predict and
// update of fusion-ekf's EKF and of one fukf local UKF with 4 and 8 tags in view, and the
// composite 100 Hz step of issue 6 — predict every step, a stacked wheel + compass update
// every 10th step, a range update every 100th, and for fukf the master fusion and reset
// every 10th step (10 Hz output).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <vector>

#include "tagnav/estimators/song_common.hpp"
#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/federated.hpp"
#include "tagnav/filter/ukf.hpp"

namespace {

using tagnav::estimators::song::FusionMeasurement;
using tagnav::estimators::song::MotionInput;
using tagnav::estimators::song::MotionModel;
using tagnav::estimators::song::RangeObservation;
using tagnav::estimators::song::State;
using tagnav::estimators::song::StateMatrix;
namespace filter = tagnav::filter;

State initial_state() { return (State() << 1.0, 0.5, 8.0, 0.5, 0.06).finished(); }
StateMatrix initial_covariance() {
  return (Eigen::Matrix<double, 5, 1>() << 1.0, 1.0, 0.25, 0.25, 0.01).finished().asDiagonal();
}
const MotionInput kInput(0.1, 0.05, 0.01);

// Ranges to `tags` wall tags around the vehicle (two walls, 6 m apart, S §4.1), consistent
// with the state so the filter stays in a steady regime across iterations.
FusionMeasurement range_measurement(int tags, const State& x) {
  FusionMeasurement m;
  for (int i = 0; i < tags; ++i) {
    RangeObservation r;
    r.tag_id = static_cast<tagnav::io::TagId>(i);
    r.p_tag_enu =
        Eigen::Vector3d(x(0) + 6.0 * (i / 2) - 3.0 * (tags / 4), (i % 2 == 0) ? 3.0 : -3.0, 0.0);
    r.range_m = (r.p_tag_enu.head<2>() - x.head<2>()).norm() + 0.1;
    r.sigma_m = 1.0;
    m.ranges.push_back(r);
  }
  return m;
}
FusionMeasurement vehicle_measurement(const State& x) {
  FusionMeasurement m;
  m.has_wheel = true;
  m.wheel_speed_mps = std::hypot(x(2), x(3)) + 0.01;
  m.has_compass = true;
  m.compass_yaw_rad = x(4) + 0.001;
  return m;
}

void BM_FusionEkfPredict(benchmark::State& state) {
  filter::Ekf<MotionModel> ekf(MotionModel{}, initial_state(), initial_covariance());
  for (auto _ : state) {
    ekf.reset(initial_state(), initial_covariance());
    benchmark::DoNotOptimize(ekf.predict(kInput, 0.01));
  }
}
BENCHMARK(BM_FusionEkfPredict);

void BM_FusionEkfRangeUpdate(benchmark::State& state) {
  filter::Ekf<MotionModel> ekf(MotionModel{}, initial_state(), initial_covariance());
  const FusionMeasurement m = range_measurement(static_cast<int>(state.range(0)), initial_state());
  const Eigen::VectorXd z = m.measured();
  for (auto _ : state) {
    ekf.reset(initial_state(), initial_covariance());
    benchmark::DoNotOptimize(ekf.update(m, z));
  }
}
BENCHMARK(BM_FusionEkfRangeUpdate)->Arg(4)->Arg(8);

void BM_FusionEkfStep(benchmark::State& state) {
  const int tags = static_cast<int>(state.range(0));
  filter::Ekf<MotionModel> ekf(MotionModel{}, initial_state(), initial_covariance());
  const FusionMeasurement ranges = range_measurement(tags, initial_state());
  const FusionMeasurement vehicle = vehicle_measurement(initial_state());
  const Eigen::VectorXd z_ranges = ranges.measured();
  const Eigen::VectorXd z_vehicle = vehicle.measured();
  long step = 0;
  for (auto _ : state) {
    if (step % 100 == 0) ekf.reset(initial_state(), initial_covariance());  // stay near the data
    benchmark::DoNotOptimize(ekf.predict(kInput, 0.01));
    if (step % 10 == 0) benchmark::DoNotOptimize(ekf.update(vehicle, z_vehicle));
    if (step % 100 == 0) benchmark::DoNotOptimize(ekf.update(ranges, z_ranges));
    ++step;
  }
}
BENCHMARK(BM_FusionEkfStep)->Arg(4)->Arg(8);

void BM_UkfPredict(benchmark::State& state) {
  filter::Ukf<MotionModel> ukf(MotionModel{}, initial_state(), initial_covariance());
  for (auto _ : state) {
    ukf.reset(initial_state(), initial_covariance());
    benchmark::DoNotOptimize(ukf.predict(kInput, 0.01));
  }
}
BENCHMARK(BM_UkfPredict);

void BM_UkfRangeUpdate(benchmark::State& state) {
  filter::Ukf<MotionModel> ukf(MotionModel{}, initial_state(), initial_covariance());
  const FusionMeasurement m = range_measurement(static_cast<int>(state.range(0)), initial_state());
  const Eigen::VectorXd z = m.measured();
  for (auto _ : state) {
    ukf.reset(initial_state(), initial_covariance());
    benchmark::DoNotOptimize(ukf.update(m, z));
  }
}
BENCHMARK(BM_UkfRangeUpdate)->Arg(4)->Arg(8);

// One local UKF of fukf carrying the whole composite schedule (both measurement kinds), the
// upper bound for either local filter.
void BM_UkfLocalStep(benchmark::State& state) {
  filter::Ukf<MotionModel> ukf(MotionModel{}, initial_state(), initial_covariance());
  const FusionMeasurement ranges =
      range_measurement(static_cast<int>(state.range(0)), initial_state());
  const FusionMeasurement vehicle = vehicle_measurement(initial_state());
  const Eigen::VectorXd z_ranges = ranges.measured();
  const Eigen::VectorXd z_vehicle = vehicle.measured();
  long step = 0;
  for (auto _ : state) {
    if (step % 100 == 0) ukf.reset(initial_state(), initial_covariance());
    benchmark::DoNotOptimize(ukf.predict(kInput, 0.01));
    if (step % 10 == 0) benchmark::DoNotOptimize(ukf.update(vehicle, z_vehicle));
    if (step % 100 == 0) benchmark::DoNotOptimize(ukf.update(ranges, z_ranges));
    ++step;
  }
}
BENCHMARK(BM_UkfLocalStep)->Arg(4)->Arg(8);

// fukf: two local UKFs (1: ranges, 2: wheel + compass) + fusion and reset at 10 Hz.
void BM_FukfStep(benchmark::State& state) {
  using Ukf = filter::Ukf<MotionModel>;
  std::array<Ukf, 2> locals = {Ukf(MotionModel{}, initial_state(), initial_covariance() / 0.8),
                               Ukf(MotionModel{}, initial_state(), initial_covariance() / 0.2)};
  const FusionMeasurement ranges =
      range_measurement(static_cast<int>(state.range(0)), initial_state());
  const FusionMeasurement vehicle = vehicle_measurement(initial_state());
  const Eigen::VectorXd z_ranges = ranges.measured();
  const Eigen::VectorXd z_vehicle = vehicle.measured();
  const std::array<double, 2> betas = {0.8, 0.2};
  long step = 0;
  for (auto _ : state) {
    if (step % 100 == 0) {
      for (int j = 0; j < 2; ++j) locals[j].reset(initial_state(), initial_covariance() / betas[j]);
    }
    for (auto& local : locals) benchmark::DoNotOptimize(local.predict(kInput, 0.01));
    if (step % 10 == 0) benchmark::DoNotOptimize(locals[1].update(vehicle, z_vehicle));
    if (step % 100 == 0) benchmark::DoNotOptimize(locals[0].update(ranges, z_ranges));
    if (step % 10 == 0) {
      const std::array<filter::LocalEstimate<5>, 2> estimates = {
          filter::LocalEstimate<5>{locals[0].state(), locals[0].covariance()},
          filter::LocalEstimate<5>{locals[1].state(), locals[1].covariance()}};
      const auto fused =
          filter::fuse_estimates<5>(estimates, [](int i) { return MotionModel::is_angle(i); });
      for (int j = 0; j < 2; ++j) {
        locals[j].reset(fused.x, fused.P / betas[j]);
        locals[j].set_process_noise_scale(1.0 / betas[j]);
      }
    }
    ++step;
  }
}
BENCHMARK(BM_FukfStep)->Arg(4)->Arg(8);

}  // namespace
