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

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>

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
BENCHMARK_CAPTURE(BM_LocateHourDrive, fusion_ekf, "fusion-ekf")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_LocateHourDrive, fukf, "fukf")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_LocateHourDrive, rfid_ekf, "rfid-ekf")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_LocateHourDrive, dr, "dr")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
