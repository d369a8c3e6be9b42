// Simulator throughput: a 1-hour drive on a 3 km road, tags every 0.5 m on both road edges
// (12 002 tags), 8 antennas, IMU/wheel at 100 Hz, compass 10 Hz, T's channel (40 m range,
// 3 s transmit interval, collisions). Reports the multiple of real time and the peak memory
// (docs/performance.md "Simulator").
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "tagnav/sim/profiles.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace {

tagnav::sim::Scenario hour_drive() {
  using namespace tagnav::sim;
  Scenario s;
  s.name = "bench_3km_1h";
  // 3 km: a long straight, a 300 m-radius curve with clothoids, and a straight again.
  s.road.centreline.segments = {{1200.0, 0.0, 0.0},
                                {50.0, 0.0, 1.0 / 300.0},
                                {400.0, 1.0 / 300.0, 1.0 / 300.0},
                                {50.0, 1.0 / 300.0, 0.0},
                                {1300.0, 0.0, 0.0}};
  s.road.centreline.gradient = {{500.0, 0.0}, {700.0, 0.03}, {1500.0, 0.03}, {1700.0, 0.0}};
  s.road.lane_widths_m = {3.5, 3.5};
  TagLayoutScenario layout;
  layout.kind = TagLayoutScenario::Kind::kBoundaries;
  layout.boundaries.spacing_m = 0.5;
  layout.boundaries.boundaries = tagnav::site::BoundarySet::kEdges;
  s.tags.push_back(layout);
  s.vehicle.antennas = antenna_preset("corners_midsides8", 3.5, 1.5, 0.5);
  // One hour over ~3 km: a slow crawl (0.83 m/s), so that an hour of data comes from one
  // pass of the road (the cost per second depends on the tags in range, not on the speed).
  s.motion.start_station_m = 1.0;
  s.motion.initial_speed_mps = 2990.0 / 3600.0;
  s.motion.duration_s = 3600.0;
  s.channel = channel_profile(Profile::kTogashi);
  s.sensors = sensor_profile(Profile::kSong);  // IMU 100 Hz, wheel 100 Hz, compass 10 Hz
  s.groundtruth_rate_hz = 100.0;
  return s;
}

void BM_SimulateHourDrive(benchmark::State& state) {
  const tagnav::sim::Scenario scenario = hour_drive();
  tagnav::sim::SimulationSummary summary;
  std::size_t rows = 0;
  for (auto _ : state) {
    const tagnav::io::Dataset dataset = tagnav::sim::simulate(scenario, 1, {}, &summary);
    rows = dataset.rfid.size() + dataset.imu.size() + dataset.wheel.size() +
           dataset.compass.size() + dataset.groundtruth.size();
    benchmark::DoNotOptimize(rows);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["sim_s"] = summary.duration_s;
  state.counters["tags"] = static_cast<double>(summary.tags);
  state.counters["rfid_readings"] = static_cast<double>(summary.rfid.readings);
  state.counters["packets"] = static_cast<double>(summary.rfid.transmitted);
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["peak_rss_MB"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
  state.counters["max_links"] = static_cast<double>(summary.rfid.max_active_links);
  // Multiple of real time: simulated seconds per wall-clock second.
  state.counters["x_realtime"] = benchmark::Counter(
      summary.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateHourDrive)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
