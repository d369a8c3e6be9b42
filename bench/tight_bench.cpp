// Benchmarks of the `tight` method (issue 14 speed targets, docs/methods/tight.md "Cost"):
// one RSSI reading update (distance law and image law), one IMU propagation step, and a
// whole synthetic drive located filtered and smoothed.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "tagnav/estimators/tight.hpp"
#include "tagnav/estimators/tight_filter.hpp"
#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/estimators/tight_linearisation.hpp"
#include "tagnav/estimators/tight_model.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/site/tag_database.hpp"

namespace {

using namespace tagnav;
using namespace tagnav::estimators;

tight::State bench_state() {
  tight::State x = tight::State::Zero();
  x << 20.0, -1.75, 10.0, 0.01, 0.001, 0.02, 0.01, 0.0;
  return x;
}

tight::StateMatrix bench_covariance() {
  tight::StateMatrix P = tight::StateMatrix::Identity() * 1e-4;
  P(tight::kPe, tight::kPe) = P(tight::kPn, tight::kPn) = 0.04;
  P(tight::kSpeed, tight::kSpeed) = 0.01;
  P(tight::kYaw, tight::kYaw) = 1e-4;
  return P;
}

tight::RssiReading bench_reading() {
  tight::RssiReading r;
  r.p_tag_enu = Eigen::Vector3d(26.0, -3.5, 0.0);
  r.p_antenna_body = Eigen::Vector3d(1.75, -0.75, 0.5);
  r.r1 = -70.0;
  r.rssi = -88.0;
  return r;
}

tight::RowNoise bench_noise() {
  tight::RowNoise noise;
  noise.sigma = 4.0;
  noise.huber_k = 1.5;
  noise.gate_nis = 15.1;
  return noise;
}

// Per reading: prediction + scalar update (with the smoother's lag bookkeeping, as in a run).
void BM_TightRssiUpdateDistanceLaw(benchmark::State& state) {
  tight::TightFilter filter(bench_state(), bench_covariance(), tight::ProcessNoise{});
  static_cast<void>(filter.close_epoch(0.0));
  const tight::RssiLaw law;
  const tight::RssiReading reading = bench_reading();
  const tight::RowNoise noise = bench_noise();
  for (auto _ : state) {
    const tight::ScalarPrediction p = tight::predict_rssi(filter.state(), reading, law);
    benchmark::DoNotOptimize(filter.update(p, reading.rssi, noise));
  }
}
BENCHMARK(BM_TightRssiUpdateDistanceLaw);

// The demo's tunnel (7 m x 5 m, 312 MHz, order 3: 49 rays) and a reading in it.
tight::ImageLaw bench_image_law() {
  tight::ImageLaw law;
  law.width_m = 7.0;
  law.height_m = 5.0;
  law.frequency_hz = 312e6;
  return law;
}

tight::ImageReading bench_image_reading() {
  tight::ImageReading reading;
  reading.reading = bench_reading();
  reading.tag_offset_m = -3.5;
  return reading;
}

void BM_TightRssiUpdateImageLaw(benchmark::State& state) {
  tight::TightFilter filter(bench_state(), bench_covariance(), tight::ProcessNoise{});
  static_cast<void>(filter.close_epoch(0.0));
  const tight::ImageLaw law = bench_image_law();
  const tight::ImageReading reading = bench_image_reading();
  const tight::RowNoise noise = bench_noise();
  for (auto _ : state) {
    const tight::ScalarPrediction p = tight::predict_rssi_image(filter.state(), reading, law);
    benchmark::DoNotOptimize(filter.update(p, reading.reading.rssi, noise));
  }
}
BENCHMARK(BM_TightRssiUpdateImageLaw);

// The fringe-averaged image law (TightOptions::Image::fringe_averaging): the pairwise sum
// over the rays with their coherence under the filter's (pe, pn, ψ) covariance; with
// `sigma_points`, statistically linearised over the position as well (TightOptions::
// Linearisation, the committed filter's rows while its position σ exceeds
// linearisation.above_m: the bench state's 0.2 m does): the mean point and four sigma points.
void averaged_updates(benchmark::State& state, bool sigma_points) {
  tight::TightFilter filter(bench_state(), bench_covariance(), tight::ProcessNoise{});
  static_cast<void>(filter.close_epoch(0.0));
  const tight::ImageLaw law = bench_image_law();
  tight::ImageReading reading = bench_image_reading();
  const tight::RowNoise noise = bench_noise();
  const std::array<int, 3> index{tight::kPe, tight::kPn, tight::kYaw};
  for (auto _ : state) {
    reading.state_covariance = filter.covariance()(index, index);
    const auto at = [&](const tight::State& x) {
      return tight::predict_rssi_image(x, reading, law);
    };
    tight::ScalarPrediction p = at(filter.state());
    if (sigma_points) {
      p = tight::linearise_over_position(filter.state(), filter.covariance(), p, at);
    }
    benchmark::DoNotOptimize(filter.update(p, reading.reading.rssi, noise));
  }
}

void BM_TightRssiUpdateImageLawAveraged(benchmark::State& state) { averaged_updates(state, false); }
BENCHMARK(BM_TightRssiUpdateImageLawAveraged);

void BM_TightRssiUpdateImageLawAveragedSigmaPoints(benchmark::State& state) {
  averaged_updates(state, true);
}
BENCHMARK(BM_TightRssiUpdateImageLawAveragedSigmaPoints);

// Per IMU sample: propagation of x and P (and the smoother's cross-covariance) over 10 ms.
void BM_TightImuPropagation(benchmark::State& state) {
  tight::TightFilter filter(bench_state(), bench_covariance(), tight::ProcessNoise{});
  static_cast<void>(filter.close_epoch(0.0));
  const tight::ImuInput u{0.01, 0.1, 0.0};
  for (auto _ : state) {
    filter.predict(u, 0.01);
    benchmark::DoNotOptimize(filter.state());
  }
}
BENCHMARK(BM_TightImuPropagation);

// A filtered run's filter (no lag bookkeeping) carrying state.range(0) shared errors
// (TightOptions::Correlated: ~30 tags in range on `default`), each opened by one row.
tight::TightFilter filter_with_shared(int count, const tight::RowNoise& noise) {
  tight::TightFilter filter(bench_state(), bench_covariance(), tight::ProcessNoise{});
  filter.set_track_lag(false);
  const tight::RssiLaw law;
  const tight::RssiReading reading = bench_reading();
  for (int i = 0; i < count; ++i) {
    tight::SharedError error;
    error.id = static_cast<std::size_t>(i);
    error.variance = 1.0;
    error.forget_m = 1e9;
    const tight::ScalarPrediction p = tight::predict_rssi(filter.state(), reading, law);
    static_cast<void>(filter.update(p, reading.rssi, noise, &error));
  }
  return filter;
}

void BM_TightImuPropagationShared(benchmark::State& state) {
  tight::TightFilter filter = filter_with_shared(static_cast<int>(state.range(0)), bench_noise());
  const tight::ImuInput u{0.01, 0.1, 0.0};
  for (auto _ : state) {
    filter.predict(u, 0.01);
    benchmark::DoNotOptimize(filter.state());
  }
}
BENCHMARK(BM_TightImuPropagationShared)->Arg(0)->Arg(30);

void BM_TightRssiUpdateShared(benchmark::State& state) {
  const tight::RowNoise noise = bench_noise();
  tight::TightFilter filter = filter_with_shared(static_cast<int>(state.range(0)), noise);
  const tight::RssiLaw law;
  const tight::RssiReading reading = bench_reading();
  tight::SharedError error;
  error.variance = 1.0;
  error.forget_m = 1e9;
  for (auto _ : state) {
    const tight::ScalarPrediction p = tight::predict_rssi(filter.state(), reading, law);
    benchmark::DoNotOptimize(filter.update(p, reading.rssi, noise, &error));
  }
}
BENCHMARK(BM_TightRssiUpdateShared)->Arg(1)->Arg(30);

// A synthetic drive of state.range(0) seconds at 10 m/s on a straight two-lane road: tags
// every 2 m on three lines transmitting once a second, four antennas within 20 m, IMU and
// wheel at 100 Hz, compass at 10 Hz (~1 000 events per second), known start.
struct BenchDrive {
  geo::Road road;
  site::TagDatabase tags;
  io::DatasetMeta meta;
  std::vector<io::Event> events;
};

BenchDrive make_bench_drive(double seconds) {
  const double speed = 10.0;
  const double length = speed * seconds + 100.0;
  geo::RoadSpec spec;
  spec.centreline = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(length, 0, 0)};
  spec.lane_widths_m = {3.5, 3.5};
  BenchDrive drive{geo::Road(spec), {}, {}, {}};
  drive.meta.antennas = {Eigen::Vector3d(1.5, 0.75, 0.5), Eigen::Vector3d(1.5, -0.75, 0.5),
                         Eigen::Vector3d(-1.5, -0.75, 0.5), Eigen::Vector3d(-1.5, 0.75, 0.5)};
  std::vector<site::Tag> tags;
  io::TagId id = 1;
  for (double x = 0.0; x <= length; x += 2.0) {
    for (double y : {-3.5, 0.0, 3.5}) {
      site::Tag tag;
      tag.id = id++;
      tag.position_enu = Eigen::Vector3d(x, y, 0.0);
      tags.push_back(tag);
    }
  }
  drive.tags = site::TagDatabase(tags);
  std::mt19937 rng(1);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const long long steps = static_cast<long long>(std::llround(seconds * 100.0));
  for (long long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) / 100.0;
    const double x = 20.0 + speed * t;
    io::ImuRecord imu;
    imu.t = t;
    imu.accel = Eigen::Vector3d(0.05 * gauss(rng), 0.0, 9.81);
    imu.gyro = Eigen::Vector3d(0.0, 0.0, 0.003 * gauss(rng));
    drive.events.emplace_back(imu);
    // Tags near the car whose once-a-second phase falls on this step.
    const auto first = static_cast<long long>(std::max(0.0, (x - 20.0) / 2.0));
    for (long long i = first; i <= first + 20; ++i) {
      for (int line = 0; line < 3; ++line) {
        const std::size_t index = static_cast<std::size_t>(3 * i + line);
        if (index >= tags.size()) continue;
        const site::Tag& tag = tags[index];
        if (static_cast<long long>(tag.id * 37 % 100) != k % 100) continue;
        for (int a = 0; a < 4; ++a) {
          const Eigen::Vector3d& l = drive.meta.antennas[static_cast<std::size_t>(a)];
          const Eigen::Vector3d antenna(x + l.x(), -1.75 + l.y(), l.z());
          const double d = (antenna - tag.position_enu).norm();
          if (d > 20.0) continue;
          drive.events.emplace_back(
              io::RfidRecord{t, a, tag.id, -70.0 - 20.0 * std::log10(d) + 2.0 * gauss(rng)});
        }
      }
    }
    drive.events.emplace_back(io::WheelRecord{t, speed + 0.1 * gauss(rng)});
    if (k % 10 == 0) drive.events.emplace_back(io::CompassRecord{t, 0.02 * gauss(rng)});
  }
  return drive;
}

void run_drive(benchmark::State& state, bool smooth) {
  const BenchDrive drive = make_bench_drive(static_cast<double>(state.range(0)));
  EstimatorContext context;
  context.meta = &drive.meta;
  context.tags = &drive.tags;
  context.road = &drive.road;
  TightOptions options;
  options.initial.position = Eigen::Vector2d(20.0, -1.75);
  options.initial.yaw = 0.0;
  options.initial.speed_mps = 10.0;
  options.smooth = smooth;
  for (auto _ : state) {
    TightEstimator estimator(context, options);
    std::vector<Estimate> out;
    for (const io::Event& event : drive.events) estimator.process(event, out);
    estimator.finish(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["events"] = static_cast<double>(drive.events.size());
}

void BM_TightDriveFiltered(benchmark::State& state) { run_drive(state, false); }
void BM_TightDriveSmoothed(benchmark::State& state) { run_drive(state, true); }
// 600 s: a tenth of the 1-hour drive (the cost is linear in the events; memory of a
// 1-hour smoothed run is one 1.7 kB record per 0.1 s epoch, ~60 MB).
BENCHMARK(BM_TightDriveFiltered)->Arg(600)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_TightDriveSmoothed)->Arg(600)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
