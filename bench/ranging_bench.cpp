// Ranging benchmarks (docs/performance.md "## Ranging"): exact LS-SVM training with the
// (γ, σ) search at N = 2,000, fixed-size (Nyström) training at N = 100,000 with its accuracy
// next to the exact solve, the cost of one distance() call, and what `tagnav calibrate
// --model lssvm` does (exact fit + default 5-fold cross-validation) on N ≈ 5,000 simulated
// survey readings.
//
// Data: raw per-packet samples of a log-distance channel on Song's normalised scale,
// rssi = 150 − 45 log10 d + N(0, 3²), d uniform on [0.1, 9] m (S §6.1 range), fixed seeds
// (continuous RSSI: every input distinct); and for BM_LssvmCalibrate S §6.1's protocol
// simulated by sim::generate_calibration_samples (the input `tagnav simulate
// --calibration-samples` writes: integer 0–255 readings, so few distinct inputs).

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "tagnav/ranging/calibration.hpp"
#include "tagnav/sim/calibration.hpp"

namespace {

using tagnav::ranging::Sample;
using tagnav::ranging::SampleSet;

SampleSet raw_samples(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> distance(0.1, 9.0);
  std::normal_distribution<double> shadowing(0.0, 3.0);
  SampleSet set;
  set.source = "bench";
  set.samples.resize(n);
  for (auto& s : set.samples) {
    s.distance = distance(rng);
    s.rssi = 150.0 - 45.0 * std::log10(s.distance) + shadowing(rng);
  }
  return set;
}

double rmse(const tagnav::ranging::RangingModel& model, const SampleSet& test) {
  return tagnav::ranging::evaluate(model, test.samples).distance_error.rms;
}

void BM_LssvmExactTrain(benchmark::State& state) {
  const SampleSet set = raw_samples(static_cast<std::size_t>(state.range(0)), 1);
  for (auto _ : state) {
    auto fit = tagnav::ranging::fit_lssvm(set);
    benchmark::DoNotOptimize(fit.model);
  }
  const auto fit = tagnav::ranging::fit_lssvm(set);
  state.counters["search_evals"] = fit.summary.search_evaluations;
  state.counters["test_rmse_m"] = rmse(*fit.model, raw_samples(20000, 99));
}
BENCHMARK(BM_LssvmExactTrain)->Arg(2000)->Unit(benchmark::kMillisecond)->Iterations(3);

// S §6.1's survey in the tunnel channel with `seconds` readings per location instead of 300:
// 45 locations × 4 tags × seconds readings at 1 Hz (28 s: ≈ 5,000 samples).
SampleSet survey_samples(double seconds, std::uint64_t seed) {
  tagnav::sim::CalibrationOptions options;
  options.site = tagnav::sim::CalibrationSite::kTunnel;
  options.duration_s = seconds;
  options.seed = seed;
  SampleSet set;
  set.source = "simulated tunnel survey";
  for (const auto& raw : tagnav::sim::generate_calibration_samples(options).raw) {
    Sample s;
    s.distance = raw.distance_m;
    s.rssi = raw.rssi;
    s.tag_id = raw.tag_id;
    set.samples.push_back(s);
  }
  return set;
}

// `tagnav calibrate SAMPLES --model lssvm` without the file I/O: the exact fit (default
// (γ, σ) search) and the default 5-fold cross-validation (five more fits, each re-searched).
void BM_LssvmCalibrate(benchmark::State& state) {
  const SampleSet set = survey_samples(static_cast<double>(state.range(0)), 1);
  for (auto _ : state) {
    auto fit = tagnav::ranging::fit_lssvm(set);
    benchmark::DoNotOptimize(fit.model);
    auto cv = tagnav::ranging::cross_validate(tagnav::ranging::ModelKind::kLssvm, set);
    benchmark::DoNotOptimize(cv);
  }
  const auto fit = tagnav::ranging::fit_lssvm(set);
  const auto cv = tagnav::ranging::cross_validate(tagnav::ranging::ModelKind::kLssvm, set);
  state.counters["samples"] = static_cast<double>(set.samples.size());
  state.counters["distinct_rssi"] = static_cast<double>(fit.summary.prototypes);
  state.counters["cv_rmse_m"] = cv.distance_error.rms;
}
BENCHMARK(BM_LssvmCalibrate)->Arg(28)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_LssvmFixedSizeTrain(benchmark::State& state) {
  const SampleSet set = raw_samples(static_cast<std::size_t>(state.range(0)), 2);
  tagnav::ranging::FixedSizeOptions options;
  options.prototypes = static_cast<std::size_t>(state.range(1));
  for (auto _ : state) {
    auto fit = tagnav::ranging::fit_lssvm_fixed_size(set, options);
    benchmark::DoNotOptimize(fit.model);
  }
  const auto fit = tagnav::ranging::fit_lssvm_fixed_size(set, options);
  // Accuracy next to the exact solve: the exact LS-SVM on the first 2,000 samples (what is
  // affordable), both judged on 20,000 independent samples; and the pure approximation error,
  // fixed-size vs exact trained on the same 2,000 samples.
  SampleSet subset = set;
  subset.samples.resize(2000);
  const auto exact = tagnav::ranging::fit_lssvm(subset);
  const auto fixed_subset = tagnav::ranging::fit_lssvm_fixed_size(subset, options);
  const SampleSet test = raw_samples(20000, 99);
  const double fixed_rmse = rmse(*fit.model, test);
  const double exact_rmse = rmse(*exact.model, test);
  state.counters["centres"] = static_cast<double>(fit.summary.prototypes);
  state.counters["test_rmse_fixed_m"] = fixed_rmse;
  state.counters["test_rmse_exact2k_m"] = exact_rmse;
  state.counters["rmse_ratio"] = fixed_rmse / exact_rmse;
  state.counters["same2k_rmse_ratio"] = rmse(*fixed_subset.model, test) / exact_rmse;
}
BENCHMARK(BM_LssvmFixedSizeTrain)
    ->Args({100000, 50})
    ->Args({100000, 100})
    ->Args({100000, 200})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

template <bool kFixedSize>
void BM_Predict(benchmark::State& state) {
  const SampleSet set = raw_samples(kFixedSize ? 100000 : 2000, 3);
  tagnav::ranging::FixedSizeOptions options;
  options.prototypes = static_cast<std::size_t>(state.range(0));
  const auto model = kFixedSize ? tagnav::ranging::fit_lssvm_fixed_size(set, options).model
                                : tagnav::ranging::fit_lssvm(set).model;
  // Cycle through the calibrated range so branch prediction and the window vary.
  std::vector<double> rssi(1024);
  for (std::size_t i = 0; i < rssi.size(); ++i) rssi[i] = 100.0 + 100.0 * i / rssi.size();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model->distance(rssi[i++ & 1023U]));
  }
  state.counters["centres"] = static_cast<double>(model->parameters().centres.size());
}
BENCHMARK(BM_Predict<true>)->Arg(50)->Arg(100)->Arg(200)->Name("BM_PredictFixedSize");
BENCHMARK(BM_Predict<false>)->Arg(0)->Name("BM_PredictExact2000");

}  // namespace
