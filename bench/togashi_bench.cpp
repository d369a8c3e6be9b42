// Cost of one Togashi estimation epoch (T Tab. I): 8 antennas x 33 received signals
// (T Fig. 8's maximum), i.e. 528 pair-wise points (eq. (3)) per antenna, eq. (4), eq. (5).
// docs/performance.md, section "Togashi".
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tagnav/estimators/togashi.hpp"
#include "tagnav/estimators/togashi_geometry.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/site/tag_database.hpp"

namespace {

using namespace tagnav;
using namespace tagnav::estimators;

constexpr int kAntennas = 8;
constexpr int kSignals = 33;

std::vector<Eigen::Vector3d> eight_antennas() {
  return {{1.75, 0.75, 1.0}, {1.75, -0.75, 1.0}, {-1.75, 0.75, 1.0}, {-1.75, -0.75, 1.0},
          {0.0, 0.75, 1.0},  {0.0, -0.75, 1.0},  {1.75, 0.0, 1.0},   {-1.75, 0.0, 1.0}};
}

// The arithmetic of one epoch on fixed inputs: eq. (3) for all pairs, eq. (4), eq. (5).
void BM_TogashiEpochCore(benchmark::State& state) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> along(-20.0, 20.0);
  std::normal_distribution<double> shadowing(0.0, 0.3);
  const std::vector<Eigen::Vector3d> arms = eight_antennas();
  std::vector<std::vector<Eigen::Vector3d>> tags(kAntennas);
  std::vector<std::vector<double>> distances(kAntennas);
  for (int r = 0; r < kAntennas; ++r) {
    for (int h = 0; h < kSignals; ++h) {
      const Eigen::Vector3d tag(along(rng), h % 2 == 0 ? 1.75 : -1.75, 0.0);
      tags[r].push_back(tag);
      distances[r].push_back((tag - arms[r]).norm() * std::exp(shadowing(rng)));
    }
  }
  // ln d once per signal, as the estimator does.
  std::vector<std::vector<double>> log_distances(kAntennas);
  for (int r = 0; r < kAntennas; ++r) {
    for (const double d : distances[static_cast<std::size_t>(r)])
      log_distances[static_cast<std::size_t>(r)].push_back(std::log(d));
  }
  togashi::WeightingOptions weighting;  // defaults: epsilon 1 cm, cap 200
  std::vector<Eigen::Vector3d> points;
  std::vector<double> logs;
  std::vector<Eigen::Vector3d> antennas(kAntennas);
  int exponent_sum = 0;
  for (auto _ : state) {
    for (int r = 0; r < kAntennas; ++r) {
      points.clear();
      logs.clear();
      for (int a = 0; a < kSignals; ++a) {
        for (int b = a + 1; b < kSignals; ++b) {
          const auto& da = distances[r][static_cast<std::size_t>(a)];
          const auto& db = distances[r][static_cast<std::size_t>(b)];
          const togashi::PairPoint pair = togashi::pairwise_point(
              tags[r][static_cast<std::size_t>(a)], da, tags[r][static_cast<std::size_t>(b)], db);
          if (pair.status != togashi::PairStatus::kOk) continue;
          points.push_back(pair.point);
          logs.push_back(log_distances[r][static_cast<std::size_t>(a)] +
                         log_distances[r][static_cast<std::size_t>(b)]);
        }
      }
      const togashi::WeightingResult result = togashi::dynamic_weighting(points, logs, weighting);
      antennas[static_cast<std::size_t>(r)] = result.point;
      exponent_sum += result.exponent;
    }
    benchmark::DoNotOptimize(togashi::centre_from_antenna_pairs(antennas, arms));
  }
  state.counters["pairs_per_antenna"] = static_cast<double>(kSignals * (kSignals - 1) / 2);
  state.counters["mean_exponent"] =
      static_cast<double>(exponent_sum) / static_cast<double>(state.iterations() * kAntennas);
}
BENCHMARK(BM_TogashiEpochCore)->Unit(benchmark::kMicrosecond);

// The whole streaming estimator (tag look-up, IMU displacement per reception, eq. (2)-(7)) on
// a 20 s straight drive with ~33 receptions per antenna in each 3 s window; time per epoch.
// Argument: the reception window in tenths of a second (10 = the default 1 s since
// 2026-12-14, 30 = the 3 s window the earlier measurements in docs/performance.md used).
void BM_TogashiEstimatorPerEpoch(benchmark::State& state) {
  TogashiOptions options;
  options.reception_window_s = static_cast<double>(state.range(0)) / 10.0;
  io::DatasetMeta meta;
  meta.antennas = eight_antennas();
  std::vector<site::Tag> tag_list;
  for (int k = 0; k < 400; ++k) {
    for (const double y : {-1.75, 1.75}) {
      site::Tag tag;
      tag.id = static_cast<io::TagId>(tag_list.size() + 1);
      tag.position_enu = Eigen::Vector3d(-40.0 + k * 1.0, y, 0.0);
      tag_list.push_back(tag);
    }
  }
  const site::TagDatabase tags(tag_list);
  constexpr double kSpeed = 8.0;
  constexpr double kDuration = 20.0;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> phase(0.0, 3.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::pair<double, io::Event>> timed;
  for (const site::Tag& tag : tags.tags()) {
    for (double t = phase(rng); t < kDuration; t += 3.0) {
      for (int a = 0; a < kAntennas; ++a) {
        const Eigen::Vector3d antenna =
            Eigen::Vector3d(kSpeed * t, 0, 0) + meta.antennas[static_cast<std::size_t>(a)];
        const double d = (antenna - tag.position_enu).norm();
        // 80 tags within 20 m, kept with probability 0.41: ~33 per antenna per 3 s window.
        if (d > 20.0 || unit(rng) > 0.41) continue;
        timed.emplace_back(t, io::RfidRecord{t, a, tag.id, -70.0 - 20.0 * std::log10(d)});
      }
    }
  }
  for (int k = 0; k <= static_cast<int>(kDuration * 30); ++k) {
    timed.emplace_back(k / 30.0, io::ImuRecord{k / 30.0, {0, 0, 9.80665}, {0, 0, 0}});
  }
  std::stable_sort(timed.begin(), timed.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  EstimatorContext context;
  context.meta = &meta;
  context.tags = &tags;
  std::size_t epochs = 0;
  double signals = 0.0;
  for (auto _ : state) {
    TogashiEstimator estimator(context, options);
    std::vector<Estimate> out;
    for (const auto& [t, event] : timed) estimator.process(event, out);
    estimator.finish(out);
    epochs += estimator.epochs().size();
    for (const auto& estimate : out) signals += estimate.signals_used;
    benchmark::DoNotOptimize(out.data());
  }
  // Time per epoch = reported time per iteration / epochs_per_run.
  state.counters["epochs_per_run"] =
      static_cast<double>(epochs) /
      static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
  state.counters["signals_per_antenna"] =
      signals / static_cast<double>(std::max<std::size_t>(epochs, 1)) / kAntennas;
}
BENCHMARK(BM_TogashiEstimatorPerEpoch)->Arg(10)->Arg(30)->Unit(benchmark::kMillisecond);

}  // namespace
