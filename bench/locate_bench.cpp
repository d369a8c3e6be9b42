// Locate throughput (docs/performance.md "## Locate throughput", issue 6): what `tagnav locate`
// does in batch mode — io::read_dataset of the directory, then estimators::run_method — on a
// 1-hour drive with IMU and wheel at 100 Hz, compass at 10 Hz and RFID at 1 Hz in a Song-
// profile straight tunnel (S §6: walls tagged every 6 m). The drive is simulated once per
// process and written to a temporary directory; every iteration reads it back (parsing
// included) and runs one method. Counters: x_realtime = drive seconds per second of wall time
// for parse + run (cpu_x_realtime: per second of process CPU time), and the two parts.
#include <benchmark/benchmark.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/event_pipeline.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace {

constexpr double kDriveS = 3600.0;

// 18 km/h for an hour: 18 km of straight two-lane tunnel, ~6 000 wall tags.
const char* const kScenario = R"(
name: locate_bench_song_1h
seed: 1
profile: song
road: {shape: straight, length_m: 18100, lanes: 2, lane_width_m: 3.0, tunnel_height_m: 5.0}
tags: {layout: walls, spacing_m: 6, start_station_m: 15, end_station_m: 18085}
vehicle: {length_m: 4.3, width_m: 1.7, antennas: centre}
channel: {profile: song}
sensors: {profile: song}
motion:
  start_station_m: 2
  start_lane: 0
  initial_speed_kmh: 18
  duration_s: 3600
  speed:
    - {kind: constant, duration_s: 3600}
)";

// The estimators' log-distance fallback fitted to the song channel on its 0-255 scale
// (src/sim/profiles_song.cpp: -90..-30 dBm -> 0..255, -50 dBm at 1 m -> 170, 20 dB per
// decade -> 85 units, i.e. 10 n = 85): keeps the ranges within the methods' limits without
// a trained LS-SVM file, whose prediction costs ~60 ns a reading (docs/performance.md).
const char* const kConfig = "{ranging: {r1: 170, exponent: 8.5}}";

// The simulated drive on disk, written on first use and removed at exit. With the
// environment variable TAGNAV_LOCATE_BENCH_DATASET set to a directory, that dataset is used
// as it is (e.g. one drive shared by builds compared before and after a change; a missing
// directory is written first and kept).
class HourDrive {
 public:
  HourDrive() {
    const char* given = std::getenv("TAGNAV_LOCATE_BENCH_DATASET");
    keep_ = given != nullptr && *given != '\0';
    directory_ = keep_ ? std::filesystem::path(given)
                       : std::filesystem::temp_directory_path() /
                             ("tagnav_locate_bench_" + std::to_string(::getpid()));
    if (keep_ && std::filesystem::exists(directory_ / "dataset.yaml")) return;
    const tagnav::sim::Scenario scenario =
        tagnav::sim::parse_scenario(kScenario, "locate_bench.cpp");
    tagnav::io::write_dataset(tagnav::sim::simulate(scenario, scenario.seed), directory_.string());
  }
  ~HourDrive() {
    if (keep_) return;
    std::error_code ignored;
    std::filesystem::remove_all(directory_, ignored);
  }
  HourDrive(const HourDrive&) = delete;
  HourDrive& operator=(const HourDrive&) = delete;
  [[nodiscard]] std::string directory() const { return directory_.string(); }

 private:
  std::filesystem::path directory_;
  bool keep_ = false;
};

const HourDrive& hour_drive() {
  static const HourDrive drive;
  return drive;
}

void BM_LocateHourDrive(benchmark::State& state, const char* method) {
  const std::string directory = hour_drive().directory();
  const YAML::Node config = YAML::Load(kConfig);
  double parse_s = 0.0;
  double run_s = 0.0;
  double cpu_s = 0.0;
  std::size_t events = 0;
  std::size_t estimates = 0;
  for (auto _ : state) {
    const std::clock_t cpu_start = std::clock();
    const auto start = std::chrono::steady_clock::now();
    const tagnav::io::Dataset dataset = tagnav::io::read_dataset(directory);
    const auto parsed = std::chrono::steady_clock::now();
    const tagnav::estimators::DatasetContext context(dataset, nullptr);
    const auto run = tagnav::estimators::run_method(method, config, dataset, context);
    const auto done = std::chrono::steady_clock::now();
    cpu_s += static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    parse_s += std::chrono::duration<double>(parsed - start).count();
    run_s += std::chrono::duration<double>(done - parsed).count();
    events = run.events_total;
    estimates = run.estimates.size();
    benchmark::DoNotOptimize(estimates);
  }
  const auto iterations = static_cast<double>(state.iterations());
  state.counters["parse_ms"] = 1e3 * parse_s / iterations;
  state.counters["run_ms"] = 1e3 * run_s / iterations;
  state.counters["x_realtime"] = kDriveS * iterations / (parse_s + run_s);
  // On a shared machine the process CPU time is the figure per core (docs/performance.md).
  state.counters["cpu_x_realtime"] = kDriveS * iterations / cpu_s;
  state.counters["events"] = static_cast<double>(events);
  state.counters["estimates"] = static_cast<double>(estimates);
}
// One benchmark per method, named BM_LocateHourDrive/<method with '_' for '-'>.
const bool kLocateBenchmarksRegistered = [] {
  for (const char* method :
       {"fusion-ekf", "fukf", "rfid-ekf", "dr", "ukf", "multilateration", "tight"}) {
    std::string name = std::string("BM_LocateHourDrive/") + method;
    std::replace(name.begin(), name.end(), '-', '_');
    benchmark::RegisterBenchmark(name.c_str(), BM_LocateHourDrive, method)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1);
  }
  return true;
}();

// ----- What the event pipeline costs (issue 12: "the pipeline adds <= 5 % to the 1-hour
// locate of every method") -------------------------------------------------------------
// The same events of the 1-hour drive, fed by run_estimator (io::EventStream, as `locate`
// does) to (a) a consumer that only touches each event and (b) an EventPipeline whose hooks
// only touch what they are given and account for it: (b) - (a) is the pipeline's own cost
// (checks, tag and antenna look-up, grouping, the epoch grid, accounting), to be compared
// with each method's whole locate above. No lane recognition (no road passed).

// (a) Every event's time summed, every event counted as used.
class DirectConsumer final : public tagnav::estimators::Estimator {
 public:
  [[nodiscard]] std::string name() const override { return "direct"; }
  void process(const tagnav::io::Event& event,
               std::vector<tagnav::estimators::Estimate>&) override {
    sink_ += tagnav::io::event_time(event);
    ++summary_.events_used;
  }
  void finish(std::vector<tagnav::estimators::Estimate>&) override {
    benchmark::DoNotOptimize(sink_);
  }
  [[nodiscard]] const tagnav::estimators::RunSummary& summary() const override { return summary_; }

 private:
  tagnav::estimators::RunSummary summary_;
  double sink_ = 0.0;
};

// (b) The pipeline with hooks that do nothing but account (and no estimate at the epochs, so
// the epoch grid is walked but nothing is written).
class NullPipeline final : public tagnav::estimators::EventPipeline {
 public:
  explicit NullPipeline(const tagnav::estimators::EstimatorContext& context)
      : EventPipeline(context, tagnav::estimators::PipelineOptions{}) {}
  [[nodiscard]] std::string name() const override { return "null-pipeline"; }

 protected:
  void on_imu(const tagnav::io::ImuRecord& imu) override {
    sink_ += imu.t;
    accept();
  }
  void on_group(const tagnav::estimators::EventGroup& group) override {
    sink_ += group.t;
    accept(group.events());
  }
  std::optional<tagnav::estimators::Estimate> estimate_at(double t) override {
    sink_ += t;
    benchmark::DoNotOptimize(sink_);
    return std::nullopt;
  }

 private:
  double sink_ = 0.0;
};

// The drive read once per process (the parsing is not what is measured here).
const tagnav::io::Dataset& hour_dataset() {
  static const tagnav::io::Dataset dataset = tagnav::io::read_dataset(hour_drive().directory());
  return dataset;
}

void BM_PipelineHourDrive(benchmark::State& state, bool through_pipeline) {
  const tagnav::io::Dataset& dataset = hour_dataset();
  const tagnav::estimators::DatasetContext context(dataset, nullptr);
  double cpu_s = 0.0;
  std::size_t used = 0;
  for (auto _ : state) {
    const std::clock_t cpu_start = std::clock();
    std::optional<tagnav::estimators::RunResult> run;
    if (through_pipeline) {
      NullPipeline pipeline(context.context());
      run = tagnav::estimators::run_estimator(pipeline, dataset, nullptr);
    } else {
      DirectConsumer direct;
      run = tagnav::estimators::run_estimator(direct, dataset, nullptr);
    }
    cpu_s += static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    used = run->summary.events_used;
    benchmark::DoNotOptimize(used);
  }
  state.counters["process_cpu_ms"] = 1e3 * cpu_s / static_cast<double>(state.iterations());
  state.counters["events_used"] = static_cast<double>(used);
}
BENCHMARK_CAPTURE(BM_PipelineHourDrive, direct, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_PipelineHourDrive, null_pipeline, true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
