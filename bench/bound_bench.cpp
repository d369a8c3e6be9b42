// The PCRB of a 1-hour drive (docs/performance.md "Bound"): the simulator benchmark's drive
// (bench/sim_bench.cpp: 3 km road, tags every 0.5 m on both edges, 8 antennas, T's channel,
// IMU and wheel at 100 Hz, compass 10 Hz), simulated once outside the timing; the timed part
// is bound::compute_bound over every reading, wheel and compass sample (forward + backward).
// Target: <= 2 s (issue 13).
#include <benchmark/benchmark.h>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/sim/profiles.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace {

tagnav::sim::Scenario bound_hour_drive() {
  using namespace tagnav::sim;
  Scenario s;
  s.name = "bench_bound_3km_1h";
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
  s.motion.start_station_m = 1.0;
  s.motion.initial_speed_mps = 2990.0 / 3600.0;
  s.motion.duration_s = 3600.0;
  s.channel = channel_profile(Profile::kTogashi);
  s.sensors = sensor_profile(Profile::kSong);
  s.groundtruth_rate_hz = 100.0;
  return s;
}

void BM_BoundHourDrive(benchmark::State& state) {
  const tagnav::sim::Scenario scenario = bound_hour_drive();
  const tagnav::io::Dataset dataset = tagnav::sim::simulate(scenario, 1);
  const tagnav::bound::ChannelInformation information =
      tagnav::bound::channel_information(scenario);
  tagnav::bound::BoundResult result;
  for (auto _ : state) {
    result = tagnav::bound::compute_bound(dataset, information, {});
    // (DoNotOptimize on a double lvalue lets the "+r" asm constraint overwrite it with
    // Debian's benchmark 1.7: keep the result alive through its epoch storage instead.)
    benchmark::DoNotOptimize(result.epochs.data());
    benchmark::ClobberMemory();
  }
  state.counters["drive_s"] = dataset.groundtruth.back().t - dataset.groundtruth.front().t;
  state.counters["readings"] = static_cast<double>(result.readings_used);
  state.counters["wheel"] = static_cast<double>(dataset.wheel.size());
  state.counters["compass"] = static_cast<double>(dataset.compass.size());
  state.counters["epochs"] = static_cast<double>(result.epochs.size());
  state.counters["rms_h_mm"] = 1e3 * result.rms_horizontal_m;
  state.counters["smooth_rms_h_mm"] = 1e3 * result.smooth_rms_horizontal_m;
}
BENCHMARK(BM_BoundHourDrive)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
